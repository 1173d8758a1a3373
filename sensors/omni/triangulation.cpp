#include "sensors/omni/triangulation.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "engine/error.h"

namespace selfloc::omni {

std::optional<Vec2> triangulateEq18(double q2, double q3, double U2, double V2, double U3, double V3) {
  const double c2 = std::cos(q2), c3 = std::cos(q3);
  if (std::abs(c2) < 1e-12 || std::abs(c3) < 1e-12) return std::nullopt;
  const double t2 = std::tan(q2), t3 = std::tan(q3);
  Eigen::Matrix2d A;
  A << t2, -1.0, t3, -1.0;
  if (std::abs(t2 - t3) < 1e-12) return std::nullopt;  // eq. 18: tg q2 != tg q3
  const Eigen::Vector2d b(V2 - U2 * t2, V3 - U3 * t3);
  return Vec2(A.inverse() * b);
}

void TriangulationOptions::validate() const {
  if (!(azimuth_sigma_rad > 0.0)) throw InvalidArgument("TriangulationOptions.azimuth_sigma_rad must be > 0");
  if (!(min_parallax_rad >= 0.0)) throw InvalidArgument("TriangulationOptions.min_parallax_rad must be >= 0");
  if (max_iterations < 0) throw InvalidArgument("TriangulationOptions.max_iterations must be >= 0");
}

std::optional<Triangulation> triangulate(const std::vector<BearingView>& views, const TriangulationOptions& o) {
  o.validate();
  if (views.size() < 2) return std::nullopt;
  // Parallax: the spread of the world azimuths around their circular mean.
  std::vector<double> alpha(views.size());
  double sx = 0.0, sy = 0.0;
  for (std::size_t i = 0; i < views.size(); ++i) {
    alpha[i] = wrapAngle(views[i].pose.theta + views[i].azimuth_rad);
    sx += std::cos(alpha[i]);
    sy += std::sin(alpha[i]);
  }
  const double mean = std::atan2(sy, sx);
  double lo = 0.0, hi = 0.0;
  for (double a : alpha) {
    const double d = wrapAngle(a - mean);
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  Triangulation r;
  r.parallax_rad = hi - lo;
  if (r.parallax_rad < std::max(o.min_parallax_rad, 1e-9)) return std::nullopt;

  // Each view: the edge lies on the line through (x_i, y_i) along alpha_i,
  // sin(a) X - cos(a) Y = sin(a) x_i - cos(a) y_i  (eq. 18 times cos q, with the rotation added).
  Eigen::MatrixX2d A(views.size(), 2);
  Eigen::VectorXd b(views.size());
  for (std::size_t i = 0; i < views.size(); ++i) {
    const double s = std::sin(alpha[i]), c = std::cos(alpha[i]);
    A(i, 0) = s;
    A(i, 1) = -c;
    b(i) = s * views[i].pose.x - c * views[i].pose.y;
  }
  Eigen::Vector2d P = A.colPivHouseholderQr().solve(b);
  // A point behind a view (on the line's other half) is no triangulation, and Gauss-Newton from there
  // would only find some other point.
  auto inFront = [&](const Eigen::Vector2d& X) {
    for (std::size_t i = 0; i < views.size(); ++i)
      if (std::cos(alpha[i]) * (X.x() - views[i].pose.x) + std::sin(alpha[i]) * (X.y() - views[i].pose.y) <= 0.0)
        return false;
    return true;
  };
  if (!P.allFinite() || !inFront(P)) return std::nullopt;

  // Gauss-Newton on the azimuth residuals z_i - h_i(P), h_i = atan2(P - p_i) - theta_i.
  Eigen::Matrix2d JtJ = Eigen::Matrix2d::Zero();
  auto residuals = [&](const Eigen::Vector2d& X, Eigen::VectorXd& res, Eigen::MatrixX2d& J) {
    res.resize(views.size());
    J.resize(views.size(), 2);
    for (std::size_t i = 0; i < views.size(); ++i) {
      const double dx = X.x() - views[i].pose.x, dy = X.y() - views[i].pose.y;
      const double q = dx * dx + dy * dy;
      if (q < 1e-18) return false;
      res(i) = wrapAngle(views[i].azimuth_rad - (std::atan2(dy, dx) - views[i].pose.theta));
      J(i, 0) = -dy / q;
      J(i, 1) = dx / q;
    }
    return true;
  };
  Eigen::VectorXd res;
  Eigen::MatrixX2d J;
  if (!residuals(P, res, J)) return std::nullopt;
  for (int it = 0; it < o.max_iterations; ++it) {
    JtJ = J.transpose() * J;
    const Eigen::Vector2d step = JtJ.ldlt().solve(J.transpose() * res);
    if (!step.allFinite()) break;
    Eigen::Vector2d next = P + step;
    Eigen::VectorXd res2;
    Eigen::MatrixX2d J2;
    if (!residuals(next, res2, J2) || res2.squaredNorm() > res.squaredNorm()) break;
    P = next;
    res = res2;
    J = J2;
    r.iterations = it + 1;
    if (step.norm() < 1e-12 * (1.0 + P.norm())) break;
  }
  if (!inFront(P)) return std::nullopt;
  JtJ = J.transpose() * J;
  r.point = P;
  r.cov = o.azimuth_sigma_rad * o.azimuth_sigma_rad * JtJ.inverse();
  r.rms_residual_rad = std::sqrt(res.squaredNorm() / static_cast<double>(views.size()));
  if (!r.point.allFinite() || !r.cov.allFinite()) return std::nullopt;
  return r;
}

void ReferenceSelectionOptions::validate() const {
  if (sectors < 1) throw InvalidArgument("ReferenceSelectionOptions.sectors must be >= 1");
  if (min_age_frames < 0) throw InvalidArgument("ReferenceSelectionOptions.min_age_frames must be >= 0");
  if (!(near_distance_m > 0.0)) throw InvalidArgument("ReferenceSelectionOptions.near_distance_m must be > 0");
  if (!(ahead_weight >= 0.0 && ahead_weight <= 1.0))
    throw InvalidArgument("ReferenceSelectionOptions.ahead_weight must be in [0, 1]");
}

double referenceScore(const ReferenceCandidate& c, std::optional<double> motion, const ReferenceSelectionOptions& o) {
  const double near = o.near_distance_m / std::max(o.near_distance_m, c.distance_m);
  const double lateral =
      motion ? o.ahead_weight + (1.0 - o.ahead_weight) * std::abs(std::sin(c.azimuth_rad - *motion)) : 1.0;
  return near * lateral;
}

std::vector<std::size_t> selectReferenceEdges(const std::vector<ReferenceCandidate>& c, std::optional<double> motion,
                                              const ReferenceSelectionOptions& o) {
  o.validate();
  const double two_pi = 2.0 * std::numbers::pi;
  std::vector<std::vector<std::pair<double, std::size_t>>> sector(static_cast<std::size_t>(o.sectors));
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (c[i].age_frames < o.min_age_frames) continue;
    const double a = wrapAngle(c[i].azimuth_rad) + std::numbers::pi;  // (0, 2 pi]
    const auto k = std::min<std::size_t>(static_cast<std::size_t>(a / two_pi * o.sectors), o.sectors - 1);
    sector[k].push_back({-referenceScore(c[i], motion, o), i});
  }
  for (auto& s : sector) std::sort(s.begin(), s.end());
  std::vector<std::size_t> chosen;
  // Round after round, each sector offers its best remaining edge; within a round the better go first.
  for (std::size_t round = 0; chosen.size() < o.max_references; ++round) {
    std::vector<std::pair<double, std::size_t>> offer;
    for (const auto& s : sector)
      if (round < s.size()) offer.push_back(s[round]);
    if (offer.empty()) break;
    std::sort(offer.begin(), offer.end());
    for (const auto& [score, i] : offer) {
      if (chosen.size() >= o.max_references) break;
      chosen.push_back(i);
    }
  }
  return chosen;
}

}  // namespace selfloc::omni
