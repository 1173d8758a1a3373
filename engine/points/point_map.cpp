#include "engine/points/point_map.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>

#include "engine/error.h"
#include "engine/grid/cell_limit.h"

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
  if (!(point_sigma > 0)) throw InvalidArgument("point match point_sigma must be > 0");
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
  // Voxel averaging, in key order (voxel row, column, facing; then input order) so the map depends on
  // nothing but its input.
  std::vector<Vec2> in_p, in_v;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keys;
  for (const ScanPoints& s : scans)
    for (std::size_t k = 0; k < s.size(); ++k) {
      const Vec2& p = s.points[k];
      const auto ix = static_cast<std::int64_t>(std::floor(p.x() / o.voxel)) + (std::int64_t{1} << 30);
      const auto iy = static_cast<std::int64_t>(std::floor(p.y() / o.voxel)) + (std::int64_t{1} << 30);
      if (ix < 0 || iy < 0 || ix >= (std::int64_t{1} << 31) || iy >= (std::int64_t{1} << 31))
        throw InvalidArgument("point map: a point lies too far from the origin");
      const std::uint64_t key = (static_cast<std::uint64_t>(iy) << 33) | (static_cast<std::uint64_t>(ix) << 2) |
                                static_cast<std::uint64_t>(facing(s.view[k]));
      keys.emplace_back(key, static_cast<std::uint32_t>(in_p.size()));
      in_p.push_back(p);
      in_v.push_back(s.view[k]);
    }
  std::sort(keys.begin(), keys.end());
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i;
    Vec2 p = Vec2::Zero(), v = Vec2::Zero();
    for (; j < keys.size() && keys[j].first == keys[i].first; ++j) p += in_p[keys[j].second], v += in_v[keys[j].second];
    p_.push_back(p / static_cast<double>(j - i));
    v_.push_back(v.norm() > 1e-12 ? Vec2(v.normalized()) : in_v[keys[i].second]);
    i = j;
  }
  n_.assign(p_.size(), Vec2::Zero());
  grid_.build(p_, o.cell);
  // Normals: the principal axis of the same-facing neighbours, found on a grid of the radius' size.
  Grid near;
  near.build(p_, o.normal_radius);
  const double r2 = o.normal_radius * o.normal_radius;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    Vec2 mean = Vec2::Zero();
    Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
    std::size_t count = 0;
    near.visit(p_[i], 1, [&](std::uint32_t k) {
      const Vec2 d = p_[k] - p_[i];  // relative to the point: no cancellation far from the origin
      if (d.squaredNorm() > r2 || v_[k].dot(v_[i]) <= 0) return;
      mean += d;
      S += d * d.transpose();
      ++count;
    });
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

void PointMap::Grid::build(const std::vector<Vec2>& p, double cell_size) {
  cell = cell_size;
  if (p.empty()) return;
  double x1 = p[0].x(), y1 = p[0].y();
  x0 = x1, y0 = y1;
  for (const Vec2& q : p) x0 = std::min(x0, q.x()), y0 = std::min(y0, q.y()), x1 = std::max(x1, q.x()), y1 = std::max(y1, q.y());
  checkCells(std::floor((x1 - x0) / cell) + 1, std::floor((y1 - y0) / cell) + 1, "point map: the look-up grid");
  nx = static_cast<long>((x1 - x0) / cell) + 1;
  ny = static_cast<long>((y1 - y0) / cell) + 1;
  start.assign(static_cast<std::size_t>(nx * ny + 1), 0);
  std::vector<std::uint32_t> cell_of(p.size());
  for (std::size_t k = 0; k < p.size(); ++k) {
    const long cx = std::min(nx - 1, static_cast<long>((p[k].x() - x0) / cell));
    const long cy = std::min(ny - 1, static_cast<long>((p[k].y() - y0) / cell));
    cell_of[k] = static_cast<std::uint32_t>(cy * nx + cx);
    ++start[cell_of[k] + 1];
  }
  for (std::size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
  items.resize(p.size());
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (std::size_t k = 0; k < p.size(); ++k) items[fill[cell_of[k]]++] = static_cast<std::uint32_t>(k);
}

long PointMap::nearest(const Vec2& q, const Vec2& view, double gate, bool with_normal) const {
  if (p_.empty()) return -1;
  long best = -1;
  double best_d2 = gate * gate;
  grid_.visit(q, static_cast<long>(std::ceil(gate / grid_.cell)), [&](std::uint32_t k) {
    const double d2 = (p_[k] - q).squaredNorm();
    if (d2 > best_d2 || (d2 == best_d2 && best >= 0 && static_cast<long>(k) > best)) return;
    if (v_[k].dot(view) <= 0 || (with_normal && n_[k].isZero())) return;
    best_d2 = d2, best = static_cast<long>(k);
  });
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
                                const PointMatchOptions& o, const std::optional<PosePrior>& prior) {
  PointMatchResult result;
  result.T_map_scan = T0;
  if (map.size() < 10 || scan.size() < 10) return result;
  Pose2 T = T0;
  const int total = o.iterations + o.final_iterations;
  for (int it = 0; it < total; ++it) {
    const double f = it >= o.iterations - 1 || o.iterations == 1 ? 1.0 : static_cast<double>(it) / (o.iterations - 1);
    const double gate = o.max_distance_start + f * (o.max_distance_end - o.max_distance_start);
    const double scale = o.robust_scale;
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    std::size_t used = 0;
    const PoseApplier apply(T);
    for (std::size_t i = 0; i < scan.size(); ++i) {
      const Vec2 q = apply(scan.points[i]);
      const Vec2 v = apply.rotate(scan.view[i]);
      const long k = map.nearest(q, v, gate, true);
      if (k < 0) {
        // No line near: the nearest point, if any (far clutter ahead in a corridor: sparse, but the
        // only thing that fixes the position along it).
        const long c = o.point_to_point_weight > 0 ? map.nearest(q, v, gate, false) : -1;
        if (c < 0) continue;
        const Vec2 d = q - map.point(c);
        const double w = o.point_to_point_weight / (1.0 + d.squaredNorm() / (scale * scale));
        Eigen::Matrix<double, 2, 3> J;
        J << 1, 0, -q.y(), 0, 1, q.x();
        H += w * J.transpose() * J;
        g += w * J.transpose() * d;
        ++used;
        continue;
      }
      const Vec2& n = map.normal(k);
      const double r = n.dot(q - map.point(k));
      const double w = 1.0 / (1.0 + (r / scale) * (r / scale));
      // Left perturbation q -> R(dth) q + dt: dq/dth = perp(q).
      const Eigen::Vector3d J(n.x(), n.y(), n.dot(Vec2(-q.y(), q.x())));
      H += w * J * J.transpose();
      g += w * J * r;
      ++used;
    }
    result.correspondences = used;
    if (used < 10) return result;
    if (prior) {
      // e = T - prior, with de/d(left perturbation) = [I, perp(t); 0, 1].
      H /= o.point_sigma * o.point_sigma;
      g /= o.point_sigma * o.point_sigma;
      const Pose2& P = prior->T_map_scan;
      const Eigen::Vector3d e(T.x - P.x, T.y - P.y, wrapAngle(T.theta - P.theta));
      Eigen::Matrix3d J = Eigen::Matrix3d::Identity();
      J(0, 2) = -T.y, J(1, 2) = T.x;
      const Eigen::Vector3d w(1 / (prior->sigma_translation * prior->sigma_translation),
                              1 / (prior->sigma_translation * prior->sigma_translation),
                              1 / (prior->sigma_rotation * prior->sigma_rotation));
      H += J.transpose() * w.asDiagonal() * J;
      g += J.transpose() * w.asDiagonal() * e;
    }
    // Translation and rotation damped apart: the rotation entry grows with the square of the returns'
    // range, and a damping scaled by it would freeze a translation the returns do fix.
    const double dt = o.damping * std::max(H(0, 0), H(1, 1)), dr = o.damping * H(2, 2);
    const Eigen::Vector3d delta = -(H + Eigen::Vector3d(dt, dt, dr).asDiagonal().toDenseMatrix()).ldlt().solve(g);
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

void PoseSearchOptions::validate() const {
  if (!(window_translation >= 0 && window_rotation >= 0 && window_rotation <= M_PI))
    throw InvalidArgument("pose search windows must be >= 0 (rotation at most pi)");
  if (!(resolution > 0 && rotation_step > 0 && sigma > 0 && nms_translation >= 0 && nms_rotation >= 0))
    throw InvalidArgument("pose search resolution, rotation_step and sigma must be > 0");
  if (max_points < 1 || per_rotation < 1 || candidates < 1 || max_cells < 1)
    throw InvalidArgument("pose search counts must be >= 1");
}

std::vector<PoseCandidate> searchScanOnMap(const PointMap& map, const ScanPoints& scan, const Pose2& centre,
                                           const PoseSearchOptions& o) {
  o.validate();
  std::vector<PoseCandidate> out;
  if (map.size() == 0 || scan.size() == 0) return out;
  // The likelihood grid over the map's points (Olson's rasterized cost table).
  const double margin = 3 * o.sigma;
  double x0 = map.point(0).x(), y0 = map.point(0).y(), x1 = x0, y1 = y0;
  for (std::size_t k = 0; k < map.size(); ++k) {
    const Vec2& p = map.point(k);
    x0 = std::min(x0, p.x()), y0 = std::min(y0, p.y()), x1 = std::max(x1, p.x()), y1 = std::max(y1, p.y());
  }
  x0 -= margin, y0 -= margin, x1 += margin, y1 += margin;
  const double span_x = (x1 - x0) / o.resolution + 1, span_y = (y1 - y0) / o.resolution + 1;
  if (!(span_x * span_y <= static_cast<double>(o.max_cells)))
    throw InvalidArgument("pose search: the map spans more than max_cells grid cells");
  checkCells(span_x, span_y, "pose search: the point map's likelihood grid");
  const long nx = static_cast<long>(span_x), ny = static_cast<long>(span_y);
  std::vector<float> L(static_cast<std::size_t>(nx * ny), 0.0f);
  const long reach = static_cast<long>(std::ceil(margin / o.resolution));
  const double inv2s2 = 1.0 / (2 * o.sigma * o.sigma);
  for (std::size_t k = 0; k < map.size(); ++k) {
    const Vec2& p = map.point(k);
    const long cx = static_cast<long>((p.x() - x0) / o.resolution), cy = static_cast<long>((p.y() - y0) / o.resolution);
    for (long y = std::max(0L, cy - reach); y <= std::min(ny - 1, cy + reach); ++y)
      for (long x = std::max(0L, cx - reach); x <= std::min(nx - 1, cx + reach); ++x) {
        const double dx = x0 + (static_cast<double>(x) + 0.5) * o.resolution - p.x();
        const double dy = y0 + (static_cast<double>(y) + 0.5) * o.resolution - p.y();
        float& l = L[static_cast<std::size_t>(y * nx + x)];
        l = std::max(l, static_cast<float>(std::exp(-(dx * dx + dy * dy) * inv2s2)));
      }
  }
  std::vector<Vec2> pts;
  const std::size_t stride = std::max<std::size_t>(1, (scan.size() + o.max_points - 1) / o.max_points);
  for (std::size_t i = 0; i < scan.size(); i += stride) pts.push_back(scan.points[i]);
  const long W = static_cast<long>(std::round(o.window_translation / o.resolution)), S = 2 * W + 1;
  long nr = static_cast<long>(std::floor(o.window_rotation / o.rotation_step + 1e-9));
  // A full turn: +pi and -pi are one heading.
  const bool full = 2 * static_cast<double>(nr) * o.rotation_step >= 2 * M_PI - 0.5 * o.rotation_step;
  const long nr_hi = full ? nr - 1 : nr;
  std::vector<float> score(static_cast<std::size_t>(S * S));
  std::vector<PoseCandidate> all;
  const long suppress = static_cast<long>(std::floor(o.nms_translation / o.resolution));
  for (long ir = -nr; ir <= nr_hi; ++ir) {
    const double th = centre.theta + static_cast<double>(ir) * o.rotation_step;
    std::fill(score.begin(), score.end(), 0.0f);
    const double c = std::cos(th), s = std::sin(th);
    // A translation by whole cells is a shift of the look-up: each return adds a window of the grid.
    for (const Vec2& p : pts) {
      const double qx = c * p.x() - s * p.y() + centre.x, qy = s * p.x() + c * p.y() + centre.y;
      const long bx = static_cast<long>(std::floor((qx - x0) / o.resolution)) - W;
      const long by = static_cast<long>(std::floor((qy - y0) / o.resolution)) - W;
      const long ixa = std::max(0L, -bx), ixb = std::min(S - 1, nx - 1 - bx);
      if (ixa > ixb) continue;
      for (long iy = std::max(0L, -by); iy <= std::min(S - 1, ny - 1 - by); ++iy) {
        // The grid row itself, indexed from bx + ix >= 0: a pointer to bx (< 0 near the left edge)
        // would point before the array.
        const float* row = L.data() + (by + iy) * nx;
        float* sr = &score[static_cast<std::size_t>(iy * S)];
        for (long ix = ixa; ix <= ixb; ++ix) sr[ix] += row[bx + ix];
      }
    }
    for (std::size_t pick = 0; pick < o.per_rotation; ++pick) {
      long best = -1;
      float bv = 0.0f;
      for (long i = 0; i < S * S; ++i)
        if (score[static_cast<std::size_t>(i)] > bv) bv = score[static_cast<std::size_t>(i)], best = i;
      if (best < 0) break;
      const long iy = best / S, ix = best % S;
      all.push_back({Pose2(centre.x + static_cast<double>(ix - W) * o.resolution,
                           centre.y + static_cast<double>(iy - W) * o.resolution, th),
                     static_cast<double>(bv) / static_cast<double>(pts.size())});
      for (long y = std::max(0L, iy - suppress); y <= std::min(S - 1, iy + suppress); ++y)
        for (long x = std::max(0L, ix - suppress); x <= std::min(S - 1, ix + suppress); ++x)
          score[static_cast<std::size_t>(y * S + x)] = 0.0f;
    }
  }
  std::stable_sort(all.begin(), all.end(), [](const PoseCandidate& a, const PoseCandidate& b) { return a.score > b.score; });
  for (const PoseCandidate& a : all) {
    const bool near = std::any_of(out.begin(), out.end(), [&](const PoseCandidate& b) {
      return std::hypot(a.T_map_scan.x - b.T_map_scan.x, a.T_map_scan.y - b.T_map_scan.y) < o.nms_translation &&
             std::abs(wrapAngle(a.T_map_scan.theta - b.T_map_scan.theta)) < o.nms_rotation;
    });
    if (!near) out.push_back(a);
    if (out.size() >= o.candidates) break;
  }
  return out;
}

std::size_t pointMapInliers(const PointMap& map, const ScanPoints& scan, const Pose2& T, double inlier_distance) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < scan.size(); ++i)
    n += agrees(map, T.apply(scan.points[i]), T.rotate(scan.view[i]), 2 * inlier_distance, inlier_distance, nullptr);
  return n;
}

namespace {
// Metres: two returns of one scan further apart than this are not taken to lie on one surface.
constexpr double kScanLineGap = 1.0;
}  // namespace

Eigen::Matrix3d pointMapInformation(const PointMap& map, const ScanPoints& scan, const Pose2& T, double inlier_distance) {
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  const PoseApplier apply(T);
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const Vec2 q = apply(scan.points[i]);
    const Vec2 v = apply.rotate(scan.view[i]);
    double r = 0;
    if (!agrees(map, q, v, 2 * inlier_distance, inlier_distance, &r)) continue;
    Vec2 n = Vec2::Zero();
    if (!std::isnan(r)) {
      n = map.normal(map.nearest(q, v, 2 * inlier_distance, true));
    } else {
      // No line in the map (too sparse there), but the return and its neighbours in the scan may
      // still lie on one: a far wall seen at a grazing angle, whose returns agree with the map's
      // samples point to point without saying where along the wall they are. With both neighbours
      // near, the line through them if it passes the return; with one, the line to it.
      const bool has_a = i > 0 && (scan.points[i - 1] - scan.points[i]).norm() < kScanLineGap;
      const bool has_b = i + 1 < scan.size() && (scan.points[i + 1] - scan.points[i]).norm() < kScanLineGap;
      const auto normalOf = [](const Vec2& d) { return Vec2(Vec2(-d.y(), d.x()).normalized()); };
      if (has_a && has_b) {
        const Vec2 a = apply(scan.points[i - 1]), b = apply(scan.points[i + 1]);
        if ((b - a).norm() > 1e-9 && std::abs(normalOf(b - a).dot(q - a)) < inlier_distance) n = normalOf(b - a);
      } else if (has_a || has_b) {
        const Vec2 c = apply(scan.points[has_a ? i - 1 : i + 1]);
        if ((q - c).norm() > 1e-9) n = normalOf(q - c);
      }
    }
    if (!n.isZero()) {
      const Eigen::Vector3d J(n.x(), n.y(), n.dot(Vec2(-q.y(), q.x())));
      H += J * J.transpose();
    } else {
      // A return on no line (a post's edge, clutter) fixes the pose in both directions.
      Eigen::Matrix<double, 2, 3> J;
      J << 1, 0, -q.y(), 0, 1, q.x();
      H += J.transpose() * J;
    }
  }
  return H;
}

}  // namespace selfloc
