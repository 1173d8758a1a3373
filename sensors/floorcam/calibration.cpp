#include "sensors/floorcam/calibration.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>

#include "engine/error.h"

namespace selfloc::floorcam {

void CalibrationOptions::validate() const {
  if (!(square_side_m > 0.0) || !std::isfinite(square_side_m))
    throw InvalidArgument("calibration: the square's side (--square) must be > 0, got " + std::to_string(square_side_m));
  if (min_images < 2) throw InvalidArgument("calibration: min_images must be >= 2");
  if (max_iterations < 0) throw InvalidArgument("calibration: max_iterations must be >= 0");
  if (!(min_pose_information >= 0.0)) throw InvalidArgument("calibration: min_pose_information must be >= 0");
  homography.validate();
}

std::array<Vec2, 4> orderAsFrameS(const std::array<Vec2, 4>& v) {
  std::size_t k = 0;
  for (std::size_t i = 1; i < 4; ++i) {
    const bool lower = v[i].y() > v[k].y() + 1.0 || (std::abs(v[i].y() - v[k].y()) <= 1.0 && v[i].x() < v[k].x());
    if (lower) k = i;
  }
  return {v[k], v[(k + 1) % 4], v[(k + 2) % 4], v[(k + 3) % 4]};
}

namespace {

using Vec = Eigen::VectorXd;

// A small dense Levenberg-Marquardt with a central-difference Jacobian (at most 11 parameters here).
Vec levenbergMarquardt(const std::function<Vec(const Vec&)>& residuals, Vec x, int max_iterations) {
  Vec r = residuals(x);
  double err = r.squaredNorm();
  double lambda = 1e-3;
  for (int it = 0; it < max_iterations && err > 0.0; ++it) {
    Eigen::MatrixXd J(r.size(), x.size());
    for (int k = 0; k < x.size(); ++k) {
      const double h = 1e-6 * std::max(1.0, std::abs(x(k)));
      Vec xp = x, xm = x;
      xp(k) += h;
      xm(k) -= h;
      J.col(k) = (residuals(xp) - residuals(xm)) / (2 * h);
    }
    const Eigen::MatrixXd JtJ = J.transpose() * J;
    const Vec Jtr = J.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 12 && !improved; ++tries) {
      Eigen::MatrixXd A = JtJ;
      for (int k = 0; k < x.size(); ++k) A(k, k) += lambda * std::max(JtJ(k, k), 1e-15);
      const Vec xn = x + A.ldlt().solve(-Jtr);
      const Vec rn = residuals(xn);
      const double en = rn.squaredNorm();
      if (std::isfinite(en) && en < err) {
        const double gain = (err - en) / err;
        x = xn;
        r = rn;
        err = en;
        lambda = std::max(lambda * 0.3, 1e-15);
        improved = true;
        if (gain < 1e-14) return x;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
  }
  return x;
}

Vec2 homApply(const Eigen::Matrix3d& H, const Vec2& p) {
  const Eigen::Vector3d q = H * Eigen::Vector3d(p.x(), p.y(), 1.0);
  return {q.x() / q.z(), q.y() / q.z()};
}

struct Setup {
  std::vector<Pose2> poses;                     // relative to the first view
  std::vector<std::array<Vec2, 4>> pixels;      // per view, counter-clockwise (display)
  std::array<Vec2, 4> q;                        // the square in S
  std::vector<int> shift;                       // per view: pixel vertex j is q[(j + shift) % 4]
};

// Phase 2 residuals: the vertex back-projected at view i (f_ij, in the S frame carried by the robot),
// moved by the robot's motion expressed in S (T^-1 P_i T), minus the square's vertex in S.
Vec phase2Residuals(const Setup& s, const std::vector<std::array<Vec2, 4>>& f, const Vec& t) {
  const Pose2 T(t(1), t(2), t(0));
  Vec r(8 * s.poses.size());
  for (std::size_t i = 0; i < s.poses.size(); ++i) {
    const Pose2 A = T.inverse() * s.poses[i] * T;
    for (int j = 0; j < 4; ++j) {
      const Vec2 d = A.apply(f[i][j]) - s.q[(j + s.shift[i]) % 4];
      r(8 * i + 2 * j) = d.x();
      r(8 * i + 2 * j + 1) = d.y();
    }
  }
  return r;
}

Eigen::Matrix3d homFromParams(const Vec& x) {
  Eigen::Matrix3d H;
  H << x(0), x(1), x(2), x(3), x(4), x(5), x(6), x(7), 1.0;
  return H;
}

// Joint residuals (pixels): every vertex of every view against M T^-1 P_i^-1 T q (eq. 6 at pose P_i).
Vec jointResiduals(const Setup& s, const Vec& x) {
  const Eigen::Matrix3d H = homFromParams(x);
  const Pose2 T(x(9), x(10), x(8));
  Vec r(8 * s.poses.size());
  for (std::size_t i = 0; i < s.poses.size(); ++i) {
    const Pose2 B = T.inverse() * s.poses[i].inverse() * T;
    for (int j = 0; j < 4; ++j) {
      const Vec2 q = B.apply(s.q[(j + s.shift[i]) % 4]);
      const Eigen::Vector3d p = H * Eigen::Vector3d(q.x(), q.y(), 1.0);
      const Vec2 d = Vec2(p.x() / p.z(), p.y() / p.z()) - s.pixels[i][j];
      r(8 * i + 2 * j) = d.x();
      r(8 * i + 2 * j + 1) = d.y();
    }
  }
  return r;
}

// Per view, the cyclic labelling of its vertices that best fits the current T.
void assignLabels(Setup& s, const std::vector<std::array<Vec2, 4>>& f, const Pose2& T) {
  for (std::size_t i = 0; i < s.poses.size(); ++i) {
    const Pose2 A = T.inverse() * s.poses[i] * T;
    double best = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 4; ++k) {
      double e = 0;
      for (int j = 0; j < 4; ++j) e += (A.apply(f[i][j]) - s.q[(j + k) % 4]).squaredNorm();
      if (e < best) {
        best = e;
        s.shift[i] = k;
      }
    }
  }
}

}  // namespace

CalibrationResult calibrateFloorCamera(const std::vector<CalibrationView>& views, int image_width,
                                       int image_height, const CalibrationOptions& options) {
  options.validate();
  if (image_width <= 0 || image_height <= 0) throw InvalidArgument("calibration: image size must be positive");
  if (static_cast<int>(views.size()) < options.min_images)
    throw InvalidArgument("calibration needs at least " + std::to_string(options.min_images) + " images, got " +
                          std::to_string(views.size()));
  const double side = options.square_side_m;
  Setup s;
  s.q = {Vec2(0, 0), Vec2(side, 0), Vec2(side, side), Vec2(0, side)};
  const Pose2 base_inv = views[0].robot_pose.inverse();
  for (const auto& v : views) {
    for (const auto& p : v.vertices_px)
      if (!p.allFinite()) throw InvalidArgument("calibration: " + v.name + ": a vertex is not finite");
    s.poses.push_back(base_inv * v.robot_pose);
    s.pixels.push_back(v.vertices_px);
  }
  s.pixels[0] = orderAsFrameS(s.pixels[0]);
  s.shift.assign(views.size(), 0);

  // Phase 1 (eq. 4): frame S from the first image.
  CalibrationResult res;
  const std::vector<Vec2> qv(s.q.begin(), s.q.end()), p0(s.pixels[0].begin(), s.pixels[0].end());
  HomographyFit h0;
  try {
    h0 = fitHomography(qv, p0, options.homography);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument("calibration: the square of " + views[0].name + " is degenerate: " + e.what());
  }
  res.phase1_rms_px = h0.rms_px;
  const Eigen::Matrix3d H0inv = h0.H.inverse();
  std::vector<std::array<Vec2, 4>> f(views.size());
  for (std::size_t i = 0; i < views.size(); ++i)
    for (int j = 0; j < 4; ++j) f[i][j] = homApply(H0inv, s.pixels[i][j]);

  // Phase 2 (eq. 5). Start from the square's centre, which needs no vertex labels: P_i T c_i = T c_0,
  // that is (R_i - I) d = R(alpha) c - R_i R(alpha) c_i - t_i, linear in d for each alpha of a 1 deg grid.
  const Vec2 c0(0.5 * side, 0.5 * side);
  std::vector<Vec2> ci(views.size(), Vec2::Zero());
  for (std::size_t i = 0; i < views.size(); ++i)
    for (int j = 0; j < 4; ++j) ci[i] += 0.25 * f[i][j];
  double best_cost = std::numeric_limits<double>::infinity();
  Vec t0(3);
  for (int k = 0; k < 360; ++k) {
    const double a = degToRad(k - 179.5);
    const Pose2 Ra(0, 0, a);
    Eigen::MatrixXd A(2 * views.size(), 2);
    Eigen::VectorXd b(2 * views.size());
    for (std::size_t i = 0; i < views.size(); ++i) {
      const Pose2& P = s.poses[i];
      const double c = std::cos(P.theta), sn = std::sin(P.theta);
      A.block<2, 2>(2 * i, 0) << c - 1, -sn, sn, c - 1;
      b.segment<2>(2 * i) = Ra.rotate(c0) - P.rotate(Ra.rotate(ci[i])) - P.translation();
    }
    const Eigen::Matrix2d N = A.transpose() * A + 1e-9 * Eigen::Matrix2d::Identity();
    const Vec2 d = N.ldlt().solve(A.transpose() * b);
    const double cost = (A * d - b).squaredNorm();
    if (cost < best_cost) {
      best_cost = cost;
      t0 << a, d.x(), d.y();
    }
  }
  auto p2 = [&](const Vec& t) { return phase2Residuals(s, f, t); };
  Vec t = t0;
  for (int round = 0; round < 3; ++round) {
    const std::vector<int> before = s.shift;
    assignLabels(s, f, Pose2(t(1), t(2), t(0)));
    t = levenbergMarquardt(p2, t, options.max_iterations);
    if (round > 0 && s.shift == before) break;
  }
  res.phase2_rms_m = std::sqrt(p2(t).squaredNorm() / (4.0 * views.size()));

  // Can the poses determine T? The smallest singular value of d(residuals)/d(alpha, dx, dy).
  {
    Eigen::MatrixXd J(8 * views.size(), 3);
    for (int k = 0; k < 3; ++k) {
      const double h = 1e-6;
      Vec tp = t, tm = t;
      tp(k) += h;
      tm(k) -= h;
      J.col(k) = (p2(tp) - p2(tm)) / (2 * h);
    }
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J);
    res.pose_information = svd.singularValues()(2) / 2.0;  // per view (4 vertices)
    if (!(res.pose_information >= options.min_pose_information))
      throw InvalidArgument(
          "calibration: the poses cannot determine T (information " + std::to_string(res.pose_information) +
          " < " + std::to_string(options.min_pose_information) +
          "): the robot must both turn (theta != 0) and move in another way (a translation, or a turn about "
          "another point) between the images; identical poses, or translations only, leave T undetermined");
  }

  // Joint refinement of M and T on every vertex's reprojection error.
  const Eigen::Matrix3d Hn = h0.H / h0.H(2, 2);
  Vec x(11);
  x << Hn(0, 0), Hn(0, 1), Hn(0, 2), Hn(1, 0), Hn(1, 1), Hn(1, 2), Hn(2, 0), Hn(2, 1), t(0), t(1), t(2);
  auto pj = [&](const Vec& v) { return jointResiduals(s, v); };
  if (options.joint_refinement) x = levenbergMarquardt(pj, x, options.max_iterations);

  const Vec r = pj(x);
  res.view_rms_px.resize(views.size());
  double sum = 0;
  for (std::size_t i = 0; i < views.size(); ++i) {
    double vi = 0;
    for (int j = 0; j < 4; ++j) {
      const double e2 = r(8 * i + 2 * j) * r(8 * i + 2 * j) + r(8 * i + 2 * j + 1) * r(8 * i + 2 * j + 1);
      vi += e2;
      res.max_reprojection_px = std::max(res.max_reprojection_px, std::sqrt(e2));
    }
    sum += vi;
    res.view_rms_px[i] = std::sqrt(vi / 4);
  }
  res.rms_reprojection_px = std::sqrt(sum / (4.0 * views.size()));

  vision::FloorCalibration& c = res.calibration;
  c.image_width = image_width;
  c.image_height = image_height;
  c.M = vision::cameraMatrixFromHomography(homFromParams(x));
  c.T = {wrapAngle(x(8)), x(9), x(10)};
  c.validate();
  return res;
}

}  // namespace selfloc::floorcam
