#pragma once
// Obstacles of a grid as polygons (paper section 2.3): the outlines of the obstacle cells, after the
// specks are dropped, the dotted walls closed and the small enclosed pockets filled, smoothed so that
// a staircase of cells becomes the straight line over its outer corners.
//
// The outlines run along cell edges (exact: a wall along the grid is exactly where its cells end) and
// every ring keeps the obstacle on its left: outer outlines counter-clockwise, the outlines of the
// free pockets inside an obstacle clockwise. Components are 8-connected (cells that touch at a corner
// are one obstacle), so a ring may pass twice through a cell corner.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/grid/occupancy_grid.h"
#include "engine/planning/planning_options.h"
#include "engine/geometry/pose2.h"

namespace selfloc::planning {

// A closed polygon (the last point joins the first), obstacle on the left, world metres.
struct Ring {
  std::vector<Vec2> points;
};

// Which cells count as obstacles, on the grid's cells plus a margin of `pad` cells around it (cells
// outside the grid are Unknown, so an obstacle when unknown_is_obstacle: nothing leaves the map).
struct ObstacleMask {
  double resolution = 0.05;
  Vec2 origin = Vec2::Zero();  // world lower-left corner of mask cell (0, 0)
  long width = 0, height = 0;
  long pad = 0;                // mask cell (pad, pad) is grid cell (0, 0)
  std::vector<std::uint8_t> cells;  // 1: obstacle
  bool at(long x, long y) const {
    return x >= 0 && y >= 0 && x < width && y < height &&
           cells[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)] != 0;
  }
};

// What the filters did, for reports.
struct ObstacleStats {
  std::size_t obstacle_cells_in = 0;   // cells that counted as obstacles before filtering
  std::size_t closed_cells = 0;        // cells the closing added
  std::size_t specks_dropped = 0;      // components dropped ...
  std::size_t speck_cells_dropped = 0; // ... and their cells
  std::size_t holes_filled = 0;        // enclosed pockets filled
  std::size_t rings = 0;
  std::size_t vertices_traced = 0;     // ring vertices before smoothing (corners of the cell outline)
  std::size_t vertices = 0;            // after smoothing
};

// The filtered obstacle mask of `grid` (ObstacleOptions). Throws InvalidArgument for bad options or
// an invalid grid.
ObstacleMask obstacleMask(const OccupancyGrid& grid, const ObstacleOptions& options, ObstacleStats* stats = nullptr);

// The rings of the mask's obstacle cells, smoothed by options.smoothing_m.
std::vector<Ring> obstacleRings(const ObstacleMask& mask, const ObstacleOptions& options,
                                ObstacleStats* stats = nullptr);

// Both steps.
std::vector<Ring> obstacleRings(const OccupancyGrid& grid, const ObstacleOptions& options,
                                ObstacleStats* stats = nullptr);

// Removes ring vertices whose removal only adds obstacle (a notch: the vertex lies on the obstacle side
// of the line joining its kept neighbours, or on it) and lies within `tolerance` (metres) of that
// line. Convex corners of the obstacle stay. Exposed for tests.
Ring smoothRing(const Ring& ring, double tolerance);

// Twice the signed area (positive: counter-clockwise).
double signedArea2(const Ring& ring);

}  // namespace selfloc::planning
