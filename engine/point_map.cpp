#include "engine/point_map.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <tuple>

#include "engine/error.h"

namespace selfloc {

ScanPoints ScanPoints::transformed(const Pose2& T) const {
  ScanPoints out;
  out.points.reserve(points.size());
  out.view.reserve(view.size());
  for (std::size_t k = 0; k < points.size(); ++k) {
    out.points.push_back(T.apply(points[k]));
    out.view.push_back(T.rotate(view[k]));
  }
  return out;
}

ScanPoints scanPoints(const FreeSpace& f) {
  ScanPoints out;
  const Vec2 sensor = f.sensor.translation();
  for (std::size_t k = 0; k < f.range.size(); ++k) {
    if (!(f.range[k] > 0)) continue;
    const double a = f.angle_min + static_cast<double>(k) * f.angle_increment;
    const Vec2 p = f.sensor.apply(Vec2(f.range[k] * std::cos(a), f.range[k] * std::sin(a)));
    const Vec2 v = sensor - p;
    if (v.norm() < 1e-9) continue;
    out.points.push_back(p);
    out.view.push_back(v.normalized());
  }
  return out;
}

void PointMapOptions::validate() const {
  if (!(voxel > 0 && normal_radius > 0 && max_thickness > 0 && cell > 0))
    throw InvalidArgument("point map voxel, normal_radius, max_thickness and cell must be > 0");
  if (normal_min_points < 2) throw InvalidArgument("point map normal_min_points must be >= 2");
}

void PointMatchOptions::validate() const {
  if (iterations < 1 || final_iterations < 0) throw InvalidArgument("point match iterations must be >= 1");
  if (!(max_distance_start > 0 && max_distance_end > 0 && robust_scale > 0 && inlier_distance > 0))
    throw InvalidArgument("point match distances must be > 0");
  if (!(damping >= 0)) throw InvalidArgument("point match damping must be >= 0");
}

namespace {
int facing(const Vec2& v) {
  // Quadrant of the view direction: two faces of a wall are always in different quadrants.
  const double a = std::atan2(v.y(), v.x());
  return std::clamp(static_cast<int>(std::floor((a + M_PI) / (M_PI / 2))), 0, 3);
}
}  // namespace

PointMap::PointMap(const std::vector<ScanPoints>& scans, const PointMapOptions& o) : options_(o) {
  o.validate();
  // Voxel averaging, in key order so the map does not depend on anything but its input.
  struct Item {
    std::tuple<long, long, int> key;
    std::size_t order;
    Vec2 p, v;
  };
  std::vector<Item> items;
  for (const ScanPoints& s : scans)
    for (std::size_t k = 0; k < s.size(); ++k) {
      const Vec2& p = s.points[k];
      items.push_back({{static_cast<long>(std::floor(p.x() / o.voxel)), static_cast<long>(std::floor(p.y() / o.voxel)),
                        facing(s.view[k])},
                       items.size(), p, s.view[k]});
    }
  std::sort(items.begin(), items.end(),
            [](const Item& a, const Item& b) { return std::tie(a.key, a.order) < std::tie(b.key, b.order); });
  for (std::size_t i = 0; i < items.size();) {
    std::size_t j = i;
    Vec2 p = Vec2::Zero(), v = Vec2::Zero();
    for (; j < items.size() && items[j].key == items[i].key; ++j) p += items[j].p, v += items[j].v;
    p_.push_back(p / static_cast<double>(j - i));
    v_.push_back(v.norm() > 1e-12 ? Vec2(v.normalized()) : items[i].v);
    i = j;
  }
  n_.assign(p_.size(), Vec2::Zero());
  buildGrid();
  // Normals: the principal axis of the same-facing neighbours.
  const double r2 = o.normal_radius * o.normal_radius;
  const long reach = static_cast<long>(std::ceil(o.normal_radius / o.cell));
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const long cx = static_cast<long>(std::floor((p_[i].x() - x0_) / o.cell));
    const long cy = static_cast<long>(std::floor((p_[i].y() - y0_) / o.cell));
    Vec2 mean = Vec2::Zero();
    Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
    std::size_t count = 0;
    for (long y = std::max(0L, cy - reach); y <= std::min(ny_ - 1, cy + reach); ++y)
      for (long x = std::max(0L, cx - reach); x <= std::min(nx_ - 1, cx + reach); ++x) {
        const std::size_t c = static_cast<std::size_t>(y * nx_ + x);
        for (std::uint32_t it = start_[c]; it < start_[c + 1]; ++it) {
          const std::uint32_t k = items_[it];
          if ((p_[k] - p_[i]).squaredNorm() > r2 || v_[k].dot(v_[i]) <= 0) continue;
          mean += p_[k];
          S += p_[k] * p_[k].transpose();
          ++count;
        }
      }
    if (count < o.normal_min_points) continue;
    mean /= static_cast<double>(count);
    const Eigen::Matrix2d C = S / static_cast<double>(count) - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(C);
    if (!(std::sqrt(std::max(0.0, eig.eigenvalues()(0))) < o.max_thickness)) continue;
    Vec2 n = eig.eigenvectors().col(0);
    if (n.dot(v_[i]) < 0) n = -n;
    n_[i] = n;
  }
}

void PointMap::buildGrid() {
  if (p_.empty()) return;
  double x1 = p_[0].x(), y1 = p_[0].y();
  x0_ = x1, y0_ = y1;
  for (const Vec2& q : p_)
    x0_ = std::min(x0_, q.x()), y0_ = std::min(y0_, q.y()), x1 = std::max(x1, q.x()), y1 = std::max(y1, q.y());
  const double cell = options_.cell;
  nx_ = static_cast<long>((x1 - x0_) / cell) + 1;
  ny_ = static_cast<long>((y1 - y0_) / cell) + 1;
  start_.assign(static_cast<std::size_t>(nx_ * ny_ + 1), 0);
  std::vector<std::uint32_t> cell_of(p_.size());
  for (std::size_t k = 0; k < p_.size(); ++k) {
    const long cx = std::min(nx_ - 1, static_cast<long>((p_[k].x() - x0_) / cell));
    const long cy = std::min(ny_ - 1, static_cast<long>((p_[k].y() - y0_) / cell));
    cell_of[k] = static_cast<std::uint32_t>(cy * nx_ + cx);
    ++start_[cell_of[k] + 1];
  }
  for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
  items_.resize(p_.size());
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t k = 0; k < p_.size(); ++k) items_[fill[cell_of[k]]++] = static_cast<std::uint32_t>(k);
}

long PointMap::nearest(const Vec2& q, const Vec2& view, double gate, bool with_normal) const {
  if (p_.empty()) return -1;
  const double cell = options_.cell;
  const long cx = static_cast<long>(std::floor((q.x() - x0_) / cell));
  const long cy = static_cast<long>(std::floor((q.y() - y0_) / cell));
  const long reach = static_cast<long>(std::ceil(gate / cell));
  long best = -1;
  double best_d2 = gate * gate;
  for (long y = std::max(0L, cy - reach); y <= std::min(ny_ - 1, cy + reach); ++y)
    for (long x = std::max(0L, cx - reach); x <= std::min(nx_ - 1, cx + reach); ++x) {
      const std::size_t c = static_cast<std::size_t>(y * nx_ + x);
      for (std::uint32_t it = start_[c]; it < start_[c + 1]; ++it) {
        const std::uint32_t k = items_[it];
        const double d2 = (p_[k] - q).squaredNorm();
        if (d2 > best_d2 || (d2 == best_d2 && best >= 0 && static_cast<long>(k) > best)) continue;
        if (v_[k].dot(view) <= 0 || (with_normal && n_[k].isZero())) continue;
        best_d2 = d2, best = static_cast<long>(k);
      }
    }
  return best;
}

namespace {
// Whether the return q (map frame, facing v) agrees with the map, and its point-to-line distance.
bool agrees(const PointMap& map, const Vec2& q, const Vec2& v, double gate, double inlier, double* residual) {
  const long k = map.nearest(q, v, gate, true);
  if (k >= 0) {
    const double r = map.normal(k).dot(q - map.point(k));
    if (std::abs(r) < inlier) {
      if (residual) *residual = r;
      return true;
    }
  }
  if (map.nearest(q, v, inlier, false) >= 0) {
    if (residual) *residual = std::nan("");
    return true;
  }
  return false;
}
}  // namespace

PointMatchResult matchScanToMap(const PointMap& map, const ScanPoints& scan, const Pose2& T0,
                                const PointMatchOptions& o) {
  PointMatchResult result;
  result.T_map_scan = T0;
  if (map.size() < 10 || scan.size() < 10) return result;
  Pose2 T = T0;
  const int total = o.iterations + o.final_iterations;
  for (int it = 0; it < total; ++it) {
    const double f = it >= o.iterations - 1 || o.iterations == 1 ? 1.0 : static_cast<double>(it) / (o.iterations - 1);
    const double gate = o.max_distance_start + f * (o.max_distance_end - o.max_distance_start);
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    std::size_t used = 0;
    const double c = std::cos(T.theta), s = std::sin(T.theta);
    for (std::size_t i = 0; i < scan.size(); ++i) {
      const Vec2& a = scan.points[i];
      const Vec2 q(c * a.x() - s * a.y() + T.x, s * a.x() + c * a.y() + T.y);
      const Vec2 v(c * scan.view[i].x() - s * scan.view[i].y(), s * scan.view[i].x() + c * scan.view[i].y());
      const long k = map.nearest(q, v, gate, true);
      if (k < 0) continue;
      const Vec2& n = map.normal(k);
      const double r = n.dot(q - map.point(k));
      const double w = 1.0 / (1.0 + (r / o.robust_scale) * (r / o.robust_scale));
      // Left perturbation q -> R(dth) q + dt: dq/dth = perp(q).
      const Eigen::Vector3d J(n.x(), n.y(), n.dot(Vec2(-q.y(), q.x())));
      H += w * J * J.transpose();
      g += w * J * r;
      ++used;
    }
    result.correspondences = used;
    if (used < 10) return result;
    const double lambda = o.damping * H.diagonal().maxCoeff();
    const Eigen::Vector3d delta = -(H + lambda * Eigen::Matrix3d::Identity()).ldlt().solve(g);
    if (!delta.allFinite()) return result;
    T = Pose2(delta(0), delta(1), delta(2)) * T;
    if (f == 1.0 && std::hypot(delta(0), delta(1)) < o.converged_translation &&
        std::abs(delta(2)) < o.converged_rotation)
      break;
  }
  result.T_map_scan = T;
  result.ok = true;
  double sum2 = 0;
  std::size_t lines = 0;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const Vec2 q = T.apply(scan.points[i]);
    const Vec2 v = T.rotate(scan.view[i]);
    double r = 0;
    if (!agrees(map, q, v, 2 * o.inlier_distance, o.inlier_distance, &r)) continue;
    ++result.inliers;
    if (std::isnan(r)) continue;
    const long k = map.nearest(q, v, 2 * o.inlier_distance, true);
    const Vec2& n = map.normal(k);
    const Eigen::Vector3d J(n.x(), n.y(), n.dot(Vec2(-q.y(), q.x())));
    result.hessian += J * J.transpose();
    sum2 += r * r;
    ++lines;
  }
  result.inlier_fraction = static_cast<double>(result.inliers) / static_cast<double>(scan.size());
  result.rms = lines ? std::sqrt(sum2 / static_cast<double>(lines)) : 0.0;
  return result;
}

std::size_t pointMapInliers(const PointMap& map, const ScanPoints& scan, const Pose2& T, double inlier_distance) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < scan.size(); ++i)
    n += agrees(map, T.apply(scan.points[i]), T.rotate(scan.view[i]), 2 * inlier_distance, inlier_distance, nullptr);
  return n;
}

}  // namespace selfloc
