#pragma once
// Generated partial maps for engine tests: an irregular set of walls (no symmetry, so the true
// transform is the only perfect match) and helpers to cut and move them. Segments are directed with
// the room's inside on their left, as a laser inside the room would see them.
#include <vector>

#include "engine/partial_map.h"
#include "engine/segment.h"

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

}  // namespace selfloc::testing
