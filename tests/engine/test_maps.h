#pragma once
// Generated partial maps for engine tests: an irregular set of walls (no symmetry, so the true
// transform is the only perfect match) and helpers to cut and move them. Segments are directed with
// the room's inside on their left, as a laser inside the room would see them.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "engine/geometry/partial_map.h"
#include "engine/geometry/segment.h"

namespace selfloc::testing {

// An L-shaped room with an alcove, a pillar and a slanted wall, in scan-like order.
inline std::vector<Segment> irregularRoom() {
  const std::vector<Vec2> outline = {{0, 0}, {6, 0},   {6, 2},   {7.5, 2}, {7.5, 5},
                                     {4, 5}, {3, 6.5}, {0, 6.5}, {0, 0}};
  std::vector<Segment> s;
  for (std::size_t i = 0; i + 1 < outline.size(); ++i) s.push_back({outline[i], outline[i + 1]});
  // A pillar (square, walked clockwise: it is seen from outside) and a cabinet against a wall.
  s.push_back({{2.6, 2}, {2, 2}});
  s.push_back({{2.6, 2.6}, {2.6, 2}});
  s.push_back({{2, 2.6}, {2.6, 2.6}});
  s.push_back({{2, 2}, {2, 2.6}});
  s.push_back({{6.5, 2}, {6.5, 3.2}});
  s.push_back({{6.5, 3.2}, {7.5, 3.2}});
  return s;
}

inline std::vector<Segment> transformed(const std::vector<Segment>& s, const Pose2& T) {
  std::vector<Segment> out;
  for (const auto& seg : s) out.push_back(seg.transformed(T));
  return out;
}

inline PartialMap mapOf(std::vector<Segment> s) {
  PartialMap m;
  m.segments = std::move(s);
  return m;
}

// The free space a 361-ray, 180-degree laser at `pose` (world frame) sees among `walls` (both faces
// of every wall reflect), in the frame of that pose.
inline FreeSpace castFreeSpace(const std::vector<Segment>& walls, const Pose2& pose) {
  FreeSpace f;
  f.angle_min = -std::numbers::pi / 2;
  f.angle_increment = std::numbers::pi / 360;
  f.range.assign(361, 0.0f);
  for (int k = 0; k <= 360; ++k) {
    const double a = pose.theta + f.angle_min + k * f.angle_increment;
    const Vec2 o = pose.translation(), d(std::cos(a), std::sin(a));
    double best = 1e9;
    for (const Segment& s : walls) {
      const Vec2 e = s.b - s.a;
      const double den = d.x() * e.y() - d.y() * e.x();
      if (std::abs(den) < 1e-12) continue;
      const Vec2 w = s.a - o;
      const double t = (w.x() * e.y() - w.y() * e.x()) / den;
      const double u = (w.x() * d.y() - w.y() * d.x()) / den;
      if (t > 1e-9 && u >= 0 && u <= 1) best = std::min(best, t);
    }
    if (best < 30) f.range[k] = static_cast<float>(best);
  }
  return f;
}

// A robot driving a 5 m square, 10 poses of 0.5 m a side, turning left at each corner: the truth of
// the pose graph tests, whose loop closes from pose 39 back to pose 0.
inline std::vector<Pose2> squareLoop() {
  std::vector<Pose2> truth;
  for (int k = 0; k < 40; ++k) {
    Pose2 p(0, 0, 0);
    for (int s = 0; s < k / 10; ++s) p = p * Pose2(5, 0, std::numbers::pi / 2);
    truth.push_back(p * Pose2(0.5 * (k % 10), 0, 0));
  }
  return truth;
}

}  // namespace selfloc::testing
