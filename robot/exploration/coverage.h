#pragma once
// What "the whole reachable environment" is, from the floor plan the simulation drives in: the cells
// the robot's body can cover (within half its width of a place its centre can reach from the start
// without coming nearer an obstacle than that), less the cells that touch an obstacle (a wall's cell
// is half wall). Coverage is the fraction of those the map holds as free.
#include <cstddef>
#include <vector>

#include "engine/grid/occupancy_grid.h"
#include "engine/geometry/segment.h"
#include "engine/grid/vote_grid.h"

namespace selfloc::exploration {

struct ReachableArea {
  double resolution = 0.05;
  Vec2 origin = Vec2::Zero();
  long width = 0, height = 0;
  std::vector<std::uint8_t> cells;  // 1: to be covered
  std::size_t count = 0;
};

// On the lattice of cells of `resolution` anchored at the world origin (the vote grid's), over the
// obstacles' bounding box. Throws InvalidArgument when start is not a place the robot fits.
ReachableArea reachableArea(const std::vector<Segment>& obstacles, const Vec2& start, double robot_width_m,
                            double resolution);

// Fraction of the area's cells the map holds as Free (cells on the same lattice).
double coverage(const ReachableArea& area, const VoteGrid& map);

}  // namespace selfloc::exploration
