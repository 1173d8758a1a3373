#include "engine/point_refinement.h"

#include <Eigen/Dense>
#include <cmath>

#include "engine/error.h"

namespace selfloc {

void PointRefineOptions::validate() const {
  if (iterations < 0) throw InvalidArgument("point refinement iterations must be >= 0");
  if (!(max_distance_start > 0 && max_distance_end > 0))
    throw InvalidArgument("point refinement gates must be > 0");
}

PointSet::PointSet(const FreeSpace& f, double neighbour, double cell) : cell_(cell) {
  if (!(cell > 0)) throw InvalidArgument("PointSet cell must be > 0");
  const std::size_t m = f.range.size();
  std::vector<Vec2> raw(m);
  for (std::size_t k = 0; k < m; ++k) {
    const double a = f.angle_min + static_cast<double>(k) * f.angle_increment;
    raw[k] = f.sensor.apply(Vec2(f.range[k] * std::cos(a), f.range[k] * std::sin(a)));
  }
  auto ok = [&](std::size_t k) { return f.range[k] > 0; };
  for (std::size_t k = 0; k < m; ++k) {
    if (!ok(k)) continue;
    Vec2 n = Vec2::Zero();
    if (k > 0 && k + 1 < m && ok(k - 1) && ok(k + 1) && (raw[k - 1] - raw[k]).norm() < neighbour &&
        (raw[k + 1] - raw[k]).norm() < neighbour) {
      const Vec2 t = raw[k + 1] - raw[k - 1];
      if (t.norm() > 1e-6) n = Vec2(-t.y(), t.x()).normalized();
    }
    p_.push_back(raw[k]);
    n_.push_back(n);
  }
  if (p_.empty()) return;
  double x1 = p_[0].x(), y1 = p_[0].y();
  x0_ = x1, y0_ = y1;
  for (const Vec2& q : p_) x0_ = std::min(x0_, q.x()), y0_ = std::min(y0_, q.y()), x1 = std::max(x1, q.x()), y1 = std::max(y1, q.y());
  nx_ = static_cast<long>((x1 - x0_) / cell_) + 1;
  ny_ = static_cast<long>((y1 - y0_) / cell_) + 1;
  start_.assign(static_cast<std::size_t>(nx_ * ny_ + 1), 0);
  std::vector<std::uint32_t> cell_of(p_.size());
  for (std::size_t k = 0; k < p_.size(); ++k) {
    const long cx = std::min(nx_ - 1, static_cast<long>((p_[k].x() - x0_) / cell_));
    const long cy = std::min(ny_ - 1, static_cast<long>((p_[k].y() - y0_) / cell_));
    cell_of[k] = static_cast<std::uint32_t>(cy * nx_ + cx);
    ++start_[cell_of[k] + 1];
  }
  for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
  items_.resize(p_.size());
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t k = 0; k < p_.size(); ++k) items_[fill[cell_of[k]]++] = static_cast<std::uint32_t>(k);
}

long PointSet::nearest(const Vec2& q, double gate) const {
  if (p_.empty()) return -1;
  const long cx = static_cast<long>(std::floor((q.x() - x0_) / cell_));
  const long cy = static_cast<long>(std::floor((q.y() - y0_) / cell_));
  long best = -1;
  double best_d2 = gate * gate;
  // Cells in a fixed order and points in index order; strict < keeps the lowest index among
  // equidistant points.
  for (long y = std::max(0L, cy - 1); y <= std::min(ny_ - 1, cy + 1); ++y)
    for (long x = std::max(0L, cx - 1); x <= std::min(nx_ - 1, cx + 1); ++x) {
      const std::size_t c = static_cast<std::size_t>(y * nx_ + x);
      for (std::uint32_t it = start_[c]; it < start_[c + 1]; ++it) {
        const std::uint32_t k = items_[it];
        const double d2 = (p_[k] - q).squaredNorm();
        if (d2 < best_d2 || (d2 == best_d2 && best >= 0 && static_cast<long>(k) < best))
          best_d2 = d2, best = static_cast<long>(k);
      }
    }
  return best;
}

PointRefineResult refineOnPoints(const PointSet& a, const PointSet& b, const Pose2& T0,
                                 const PointRefineOptions& options) {
  PointRefineResult result{T0, 0, false};
  if (a.size() < 10 || b.size() < 10 || options.iterations == 0) return result;
  Pose2 T = T0;
  for (int it = 0; it < options.iterations; ++it) {
    const double f = options.iterations > 1 ? static_cast<double>(it) / (options.iterations - 1) : 1.0;
    const double gate = options.max_distance_start + f * (options.max_distance_end - options.max_distance_start);
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    std::size_t used = 0;
    for (const Vec2& q2 : b.points()) {
      const Vec2 q = T.apply(q2);
      const long k = a.nearest(q, gate);
      if (k < 0 || a.normal(k).isZero()) continue;
      const Vec2& n = a.normal(k);
      const double r = n.dot(q - a.points()[k]);
      // Left perturbation, as in refineTransform: q -> R(dth) q + dt, dq/dth = perp(q).
      const Eigen::Vector3d J(n.x(), n.y(), n.dot(Vec2(-q.y(), q.x())));
      H += J * J.transpose();
      g += J * r;
      ++used;
    }
    result.correspondences = used;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(H);
    if (used < 10 || eig.eigenvalues()(0) < 1e-3 * std::max(1.0, eig.eigenvalues()(2))) return result;
    const Eigen::Vector3d delta = -H.ldlt().solve(g);
    T = Pose2(delta(0), delta(1), delta(2)) * T;
  }
  result.T_1_2 = T;
  result.ok = true;
  return result;
}

std::size_t pointInliers(const PointSet& a, const PointSet& b, const Pose2& T, double distance) {
  std::size_t n = 0;
  for (const Vec2& q : b.points()) n += a.nearest(T.apply(q), distance) >= 0;
  return n;
}

}  // namespace selfloc
