#include "engine/matching/corner.h"

#include <algorithm>
#include <cmath>

#include "engine/error.h"

namespace selfloc {

void CornerOptions::validate() const {
  if (!(vertex_tolerance >= 0))
    throw InvalidArgument("corner vertex_tolerance must be >= 0");
  if (!(min_amplitude > 0 && min_amplitude < max_amplitude && max_amplitude < std::numbers::pi))
    throw InvalidArgument("corner amplitudes must satisfy 0 < min < max < pi");
}

namespace {

// Line crossing of segments s and t, if not parallel.
std::optional<Vec2> crossing(const Segment& s, const Segment& t) {
  const Vec2 u = s.b - s.a, v = t.b - t.a;
  const double den = u.x() * v.y() - u.y() * v.x();
  if (std::abs(den) < 1e-12) return std::nullopt;
  const Vec2 w = t.a - s.a;
  const double k = (w.x() * v.y() - w.y() * v.x()) / den;
  return s.a + k * u;
}

double distanceToSegment(const Segment& s, const Vec2& x) {
  const Vec2 d = s.b - s.a;
  const double dd = d.squaredNorm();
  const double t = dd > 0 ? std::clamp((x - s.a).dot(d) / dd, 0.0, 1.0) : 0.0;
  return (s.a + t * d - x).norm();
}

}  // namespace

std::optional<Corner> makeCorner(const std::vector<Segment>& segments, int i, int j,
                                 const CornerOptions& options) {
  const Segment& s = segments[i];
  const Segment& t = segments[j];
  const auto x = crossing(s, t);
  if (!x) return std::nullopt;
  if (distanceToSegment(s, *x) > options.vertex_tolerance ||
      distanceToSegment(t, *x) > options.vertex_tolerance)
    return std::nullopt;
  const double da = s.direction(), db = t.direction();
  const double turn = wrapAngle(db - da);
  const double amplitude = std::abs(turn);
  if (amplitude < options.min_amplitude || amplitude > options.max_amplitude) return std::nullopt;
  Corner c;
  c.vertex = *x;
  c.amplitude = amplitude;
  c.strength = std::min(s.length(), t.length());
  if (turn > 0) {
    c.dir_a = da, c.dir_b = db, c.seg_a = i, c.seg_b = j;
  } else {
    c.dir_a = db, c.dir_b = da, c.seg_a = j, c.seg_b = i;
  }
  return c;
}

std::vector<Corner> allCorners(const std::vector<Segment>& segments, const CornerOptions& options) {
  std::vector<Corner> out;
  const int n = static_cast<int>(segments.size());
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (auto c = makeCorner(segments, i, j, options)) out.push_back(*c);
  return out;
}

std::vector<Corner> successiveCorners(const std::vector<Segment>& segments,
                                      const CornerOptions& options) {
  std::vector<Corner> out;
  for (int i = 0; i + 1 < static_cast<int>(segments.size()); ++i)
    if (auto c = makeCorner(segments, i, i + 1, options)) out.push_back(*c);
  return out;
}

std::vector<Corner> strongestCorners(std::vector<Corner> corners, std::size_t limit) {
  if (limit == 0 || corners.size() <= limit) return corners;
  std::vector<std::size_t> order(corners.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return corners[a].strength > corners[b].strength;
  });
  order.resize(limit);
  std::sort(order.begin(), order.end());
  std::vector<Corner> out;
  for (std::size_t k : order) out.push_back(corners[k]);
  return out;
}

Pose2 cornerTransform(const Corner& c1, const Corner& c2) {
  const double ra = wrapAngle(c1.dir_a - c2.dir_a);
  const double rb = wrapAngle(c1.dir_b - c2.dir_b);
  const double theta = ra + 0.5 * wrapAngle(rb - ra);
  const Pose2 R(0, 0, theta);
  const Vec2 t = c1.vertex - R.rotate(c2.vertex);
  return {t.x(), t.y(), theta};
}

}  // namespace selfloc
