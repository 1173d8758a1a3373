#include "engine/points/point_refinement.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "engine/error.h"

namespace selfloc {

void PointRefineOptions::validate() const {
  if (iterations < 0) throw InvalidArgument("point refinement iterations must be >= 0");
  if (!(max_distance_start > 0 && max_distance_end > 0))
    throw InvalidArgument("point refinement gates must be > 0");
  if (!(max_distance_mid >= 0) || !(huber_scale >= 0) || !(stage_converged >= 0))
    throw InvalidArgument("point refinement mid gate, Huber scale and stage step must be >= 0");
  // The points' grid is sized for the first gate.
  if (max_distance_mid > max_distance_start)
    throw InvalidArgument("point refinement mid gate must not exceed the first");
}

// The grid's cells are half the largest gate: a look-up at that gate visits at most 5 x 5 of them
// (1 m square at 0.4 m) rather than 3 x 3 cells of the gate (1.2 m), and one at a quarter of it 2 x 2.
PointSet::PointSet(const FreeSpace& f, double neighbour, double cell)
    : sensor_(f.sensor.translation()), cell_(cell / 2) {
  if (!(cell > 0)) throw InvalidArgument("PointSet cell must be > 0");
  const std::size_t m = f.range.size();
  std::vector<Vec2> raw(m);
  for (std::size_t k = 0; k < m; ++k) {
    const double a = f.angle_min + static_cast<double>(k) * f.angle_increment;
    raw[k] = f.sensor.apply(Vec2(f.range[k] * std::cos(a), f.range[k] * std::sin(a)));
  }
  auto ok = [&](std::size_t k) { return f.range[k] > 0; };
  // Are rays i and j (in range) both valid and their points within `neighbour` of each other?
  auto close = [&](std::size_t i, std::size_t j) {
    return i < m && j < m && ok(i) && ok(j) && (raw[i] - raw[j]).norm() < neighbour;
  };
  for (std::size_t k = 0; k < m; ++k) {
    if (!ok(k)) continue;
    // The tangent from both neighbours; at the end of a run of points (the edge of a shadow, the end
    // of the fan) from the two that continue the run on one side, since such a point lies on a line
    // as much as any other. Without either, the point has no normal.
    Vec2 t = Vec2::Zero();
    if (k > 0 && close(k - 1, k) && close(k, k + 1))
      t = raw[k + 1] - raw[k - 1];
    else if (close(k, k + 1) && close(k + 1, k + 2))
      t = raw[k + 2] - raw[k];
    else if (k > 1 && close(k - 1, k) && close(k - 2, k - 1))
      t = raw[k] - raw[k - 2];
    Vec2 n = Vec2::Zero();
    if (t.norm() > 1e-6) n = Vec2(-t.y(), t.x()).normalized();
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
  cell_points_.reserve(items_.size());
  for (std::uint32_t k : items_) cell_points_.push_back(p_[k]);
}

long PointSet::nearest(const Vec2& q, double gate) const {
  if (p_.empty()) return -1;
  // Only the cells the gate's square overlaps (a hair wider, so rounding cannot drop a point within
  // the gate): a point outside them is farther than the gate on x or y.
  const double reach = gate * (1 + 1e-9) + 1e-12;
  const long xa = std::max(0L, static_cast<long>(std::floor((q.x() - reach - x0_) / cell_)));
  const long xb = std::min(nx_ - 1, static_cast<long>(std::floor((q.x() + reach - x0_) / cell_)));
  const long ya = std::max(0L, static_cast<long>(std::floor((q.y() - reach - y0_) / cell_)));
  const long yb = std::min(ny_ - 1, static_cast<long>(std::floor((q.y() + reach - y0_) / cell_)));
  long best = -1;
  double best_d2 = gate * gate;
  // Cells in a fixed order and points in index order; strict < keeps the lowest index among
  // equidistant points.
  for (long y = ya; y <= yb; ++y)
    for (long x = xa; x <= xb; ++x) {
      const std::size_t c = static_cast<std::size_t>(y * nx_ + x);
      for (std::uint32_t it = start_[c]; it < start_[c + 1]; ++it) {
        const std::uint32_t k = items_[it];
        const double d2 = (cell_points_[it] - q).squaredNorm();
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
  const bool staged = options.max_distance_mid > 0;
  const int stage = (options.iterations + 2) / 3;  // iterations per stage when staged
  for (int it = 0; it < options.iterations; ++it) {
    const double f = options.iterations > 1 ? static_cast<double>(it) / (options.iterations - 1) : 1.0;
    const double gate =
        !staged ? options.max_distance_start + f * (options.max_distance_end - options.max_distance_start)
        : it < stage     ? options.max_distance_start
        : it < 2 * stage ? options.max_distance_mid
                         : options.max_distance_end;
    const double c = options.huber_scale;
    auto weight = [c](double r) { return c > 0 && std::abs(r) > c ? c / std::abs(r) : 1.0; };
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    std::size_t used = 0;
    double lever2 = 0.0;
    const PoseApplier apply(T);
    for (const Vec2& q2 : b.points()) {
      const Vec2 q = apply(q2);
      const long k = a.nearest(q, gate);
      if (k < 0) continue;
      ++used;
      lever2 += q.squaredNorm();
      // Left perturbation, as in refineTransform: q -> R(dth) q + dt, dq/dth = perp(q).
      const Vec2 perp(-q.y(), q.x());
      const Vec2& n = a.normal(k);
      if (n.isZero()) {
        // No line through the point (clutter: a chair leg, a door jamb; a wall sampled sparsely):
        // matched point to point, it pins the pose in both directions. Along a corridor such points
        // are the only ones that do.
        const Vec2 d = q - a.points()[k];
        const Eigen::Vector3d Jx(1, 0, perp.x()), Jy(0, 1, perp.y());
        const double w = weight(d.norm());
        H += w * (Jx * Jx.transpose() + Jy * Jy.transpose());
        g += w * (Jx * d.x() + Jy * d.y());
        continue;
      }
      const double r = n.dot(q - a.points()[k]);
      const Eigen::Vector3d J(n.x(), n.y(), n.dot(perp));
      const double w = weight(r);
      H += w * (J * J.transpose());
      g += w * (J * r);
    }
    result.correspondences = used;
    // Conditioning in common units: the rotation column scaled by the points' RMS lever arm, so that a
    // few points fixing x along a 20 m corridor are not drowned by the rotation's metres-squared.
    const double lever = used > 0 ? std::sqrt(lever2 / static_cast<double>(used)) : 1.0;
    const Eigen::Vector3d scale(1.0, 1.0, 1.0 / std::max(lever, 1e-3));
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scale.asDiagonal() * H * scale.asDiagonal());
    if (used < 10 || eig.eigenvalues()(0) < 1e-3 * std::max(1.0, eig.eigenvalues()(2))) return result;
    const Eigen::Vector3d delta = -H.ldlt().solve(g);
    T = Pose2(delta(0), delta(1), delta(2)) * T;
    if (staged && std::hypot(delta(0), delta(1)) < options.stage_converged &&
        std::abs(delta(2)) < options.stage_converged / 10) {
      if (it >= 2 * stage) break;
      it = it < stage ? stage - 1 : 2 * stage - 1;  // on to the next stage
    }
  }
  result.T_1_2 = T;
  result.ok = true;
  return result;
}

std::size_t pointInliers(const PointSet& a, const PointSet& b, const Pose2& T, double distance) {
  std::size_t n = 0;
  const PoseApplier apply(T);
  for (const Vec2& q : b.points()) n += a.nearest(apply(q), distance) >= 0;
  return n;
}

std::size_t surfaceInliers(const PointSet& a, const PointSet& b, const Pose2& T, double gate,
                           double distance) {
  std::size_t n = 0;
  const PoseApplier apply(T);
  const Vec2 sensor_b = apply(b.sensor());
  for (const Vec2& p : b.points()) {
    const Vec2 q = apply(p);
    // Most returns of a fair candidate have a point within `distance`, which is then also the
    // nearest within the gate: the narrow look-up visits a quarter of the cells or fewer.
    long k = distance < gate ? a.nearest(q, distance) : -1;
    if (k < 0) k = a.nearest(q, gate);
    if (k < 0) continue;
    const Vec2& pa = a.points()[k];
    if ((sensor_b - q).dot(a.sensor() - pa) <= 0) continue;
    const Vec2& normal = a.normal(k);
    n += normal.isZero() ? (q - pa).norm() < distance : std::abs(normal.dot(q - pa)) < distance;
  }
  return n;
}

}  // namespace selfloc
