#pragma once
// A PNG of a grid with the grown obstacles and paths drawn over it (OpenCV), for `selfloc plan` and
// the exploration run. Written atomically.
#include <array>
#include <string>
#include <vector>

#include "engine/grid/occupancy_grid.h"
#include "engine/planning/grown_obstacles.h"
#include "engine/geometry/pose2.h"

namespace selfloc::exploration {

struct Polyline {
  std::vector<Vec2> points;
  std::array<int, 3> rgb{0, 0, 255};
  int thickness_px = 2;
  bool dots = false;  // a dot at each point instead of a line through them
};

// Free cells light, obstacles black, unknown grey; the grown obstacles (when given) tinted red; then
// the polylines, and a green disc at the first point of the first polyline and a red one at its last.
// The picture is at most max_side_px pixels on its longer side (cells scaled by a whole factor, at
// least 1). Throws IoError when the file cannot be written.
void writePlanPicture(const std::string& path, const OccupancyGrid& grid, const planning::GrownObstacles* grown,
                      const std::vector<Polyline>& lines, int max_side_px = 1600);

}  // namespace selfloc::exploration
