#pragma once
// What a planner returns.
#include <cstddef>
#include <vector>

#include "engine/geometry/pose2.h"

namespace selfloc::planning {

struct PlanResult {
  bool found = false;
  std::vector<Vec2> path;     // start ... goal (world metres); empty when not found
  double length_m = 0.0;
  std::size_t expanded = 0;   // nodes the search expanded
  std::size_t segment_tests = 0;  // segments tested against the obstacles (visibility planner)
};

inline double pathLength(const std::vector<Vec2>& path) {
  double l = 0;
  for (std::size_t i = 1; i < path.size(); ++i) l += (path[i] - path[i - 1]).norm();
  return l;
}

}  // namespace selfloc::planning
