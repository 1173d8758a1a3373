#include "engine/grid/likelihood_field.h"

#include <algorithm>
#include <cmath>

#include "engine/error.h"
#include "engine/grid/cell_limit.h"

namespace selfloc {

void LikelihoodFieldOptions::validate() const {
  if (!(cell > 0 && sigma > 0 && max_distance > 0 && max_angle > 0))
    throw InvalidArgument("likelihood field cell, sigma, max_distance and max_angle must be > 0");
}

DirectedSamples sampleSegments(const std::vector<Segment>& segments, double step) {
  if (!(step > 0)) throw InvalidArgument("sample step must be > 0");
  DirectedSamples out;
  for (const Segment& s : segments) {
    const int n = std::max(1, static_cast<int>(std::floor(s.length() / step)));
    const Vec2 dir = s.unitDirection();
    // n samples at the centres of n equal pieces: symmetric, and the midpoint when n is 1.
    for (int k = 0; k < n; ++k) {
      out.points.push_back(s.a + (s.b - s.a) * ((k + 0.5) / n));
      out.directions.push_back(dir);
    }
  }
  return out;
}

LikelihoodField::LikelihoodField(const std::vector<Segment>& map, const LikelihoodFieldOptions& o)
    : options_(o), cos_max_angle_(std::cos(o.max_angle)) {
  o.validate();
  if (map.empty()) return;
  Vec2 lo = map.front().a, hi = lo;
  for (const Segment& s : map)
    for (const Vec2& p : {s.a, s.b}) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  lo.array() -= o.max_distance + o.cell;
  hi.array() += o.max_distance + o.cell;
  checkCells(std::ceil((hi.x() - lo.x()) / o.cell) + 1, std::ceil((hi.y() - lo.y()) / o.cell) + 1,
             "map too large for a likelihood field at " + std::to_string(o.cell) + " m");
  origin_ = lo;
  width_ = static_cast<long>(std::ceil((hi.x() - lo.x()) / o.cell)) + 1;
  height_ = static_cast<long>(std::ceil((hi.y() - lo.y()) / o.cell)) + 1;
  const std::size_t cells = static_cast<std::size_t>(width_ * height_);
  distance_.assign(cells, static_cast<float>(o.max_distance));
  ux_.assign(cells, 0.0f);
  uy_.assign(cells, 0.0f);
  // Each segment writes the cells within reach of it; a cell keeps the nearest (ties: the first
  // segment, the map's order), so the field does not depend on anything but the map.
  const long reach = static_cast<long>(std::ceil(o.max_distance / o.cell)) + 1;
  for (const Segment& s : map) {
    const Vec2 d = s.b - s.a;
    const double dd = std::max(d.squaredNorm(), 1e-18);
    const Vec2 u = s.unitDirection();
    const long x0 = std::max(0L, static_cast<long>((std::min(s.a.x(), s.b.x()) - lo.x()) / o.cell) - reach);
    const long x1 = std::min(width_ - 1, static_cast<long>((std::max(s.a.x(), s.b.x()) - lo.x()) / o.cell) + reach);
    const long y0 = std::max(0L, static_cast<long>((std::min(s.a.y(), s.b.y()) - lo.y()) / o.cell) - reach);
    const long y1 = std::min(height_ - 1, static_cast<long>((std::max(s.a.y(), s.b.y()) - lo.y()) / o.cell) + reach);
    for (long y = y0; y <= y1; ++y)
      for (long x = x0; x <= x1; ++x) {
        const Vec2 c = lo + o.cell * Vec2(x + 0.5, y + 0.5);
        const double t = std::clamp((c - s.a).dot(d) / dd, 0.0, 1.0);
        const float dist = static_cast<float>((s.a + t * d - c).norm());
        const std::size_t k = static_cast<std::size_t>(y * width_ + x);
        if (dist < distance_[k])
          distance_[k] = dist, ux_[k] = static_cast<float>(u.x()), uy_[k] = static_cast<float>(u.y());
      }
  }
  wall_.resize(cells);
  for (std::size_t k = 0; k < cells; ++k) wall_[k] = distance_[k] <= static_cast<float>(0.7072 * o.cell);
  // Store the likelihood itself: the scoring loop then reads one number per sample.
  const double inv2s2 = 1.0 / (2 * o.sigma * o.sigma);
  for (float& v : distance_)
    v = v >= static_cast<float>(o.max_distance) ? 0.0f : static_cast<float>(std::exp(-v * v * inv2s2));
}

double LikelihoodField::score(const DirectedSamples& samples, const Pose2& T) const {
  if (width_ == 0) return 0.0;
  const double c = std::cos(T.theta), s = std::sin(T.theta);
  const double inv = 1.0 / options_.cell;
  double sum = 0.0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const Vec2& p = samples.points[k];
    const double fx = (c * p.x() - s * p.y() + T.x - origin_.x()) * inv;
    const double fy = (s * p.x() + c * p.y() + T.y - origin_.y()) * inv;
    if (!(fx >= 0 && fy >= 0 && fx < static_cast<double>(width_) && fy < static_cast<double>(height_)))
      continue;
    const std::size_t i = static_cast<std::size_t>(static_cast<long>(fy) * width_ + static_cast<long>(fx));
    const float v = distance_[i];
    if (v == 0.0f) continue;
    const Vec2& u = samples.directions[k];
    if ((c * u.x() - s * u.y()) * ux_[i] + (s * u.x() + c * u.y()) * uy_[i] < cos_max_angle_) continue;
    sum += v;
  }
  return sum;
}

double LikelihoodField::rayConflict(const FreeSpace& free, const Pose2& T, double margin,
                                    std::size_t stride) const {
  if (width_ == 0 || free.empty()) return 0.0;
  const Pose2 sensor = T * free.sensor;
  const Vec2 o = sensor.translation();
  const double step = 0.5 * options_.cell, inv = 1.0 / options_.cell;
  std::size_t rays = 0, crossing = 0;
  for (std::size_t k = 0; k < free.range.size(); k += std::max<std::size_t>(1, stride)) {
    const double r = free.range[k];
    if (!(r > 0)) continue;
    ++rays;
    const double a = sensor.theta + free.angle_min + static_cast<double>(k) * free.angle_increment;
    const Vec2 d(std::cos(a), std::sin(a));
    for (double t = margin; t < r - margin; t += step) {
      const double fx = (o.x() + t * d.x() - origin_.x()) * inv, fy = (o.y() + t * d.y() - origin_.y()) * inv;
      if (!(fx >= 0 && fy >= 0 && fx < static_cast<double>(width_) && fy < static_cast<double>(height_))) continue;
      const std::size_t i = static_cast<std::size_t>(static_cast<long>(fy) * width_ + static_cast<long>(fx));
      // A crossing, not a graze: a ray running along a wall (towards its return on that wall at a
      // shallow angle) passes near it without seeing through it.
      if (wall_[i] && std::abs(d.x() * uy_[i] - d.y() * ux_[i]) > 0.5) {
        ++crossing;
        break;
      }
    }
  }
  return rays > 0 ? static_cast<double>(crossing) / static_cast<double>(rays) : 0.0;
}

}  // namespace selfloc
