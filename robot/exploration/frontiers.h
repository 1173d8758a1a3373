#pragma once
// Frontier-based exploration (Yamauchi 1997): the frontier is where known free space meets unknown
// space; driving to it and looking is what makes the map grow.
#include <cstddef>
#include <vector>

#include "engine/grid/occupancy_grid.h"
#include "engine/planning/grid_planner.h"
#include "engine/geometry/pose2.h"

namespace selfloc::exploration {

struct FrontierTarget {
  bool found = false;
  Vec2 point = Vec2::Zero();     // a free place (grid centre) near the frontier
  std::size_t frontier_cells = 0;  // cells of all frontiers big enough to count
  double distance_m = 0.0;       // 8-connected grid distance from the start
};

// Free cells of `map` with a 4-neighbour Unknown (outside the grid counts as unknown), in 8-connected
// groups of at least min_cells; the nearest free cell of `reach` (on the map's lattice: same origin,
// resolution and size) within reach_m of one, by 8-connected search from the cell of `from` (or the
// nearest free cell within 1 m of it). Cells within avoid_radius_m of a point of `avoid` are skipped
// (frontiers the robot went to and could not clear).
FrontierTarget nearestFrontier(const OccupancyGrid& map, const planning::GridPlanner& reach, const Vec2& from,
                               double reach_m, std::size_t min_cells, const std::vector<Vec2>& avoid,
                               double avoid_radius_m);

}  // namespace selfloc::exploration
