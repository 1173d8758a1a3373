#pragma once
// The baseline: A* on the 8-connected cells of a grid, the way grid planners (nav2's NavFn and Smac
// 2-D, ROS 1's global_planner) plan on an inflated costmap. A cell is free when no grown obstacle
// covers any part of it, so every move of the grid path (between the centres of two free cells, a
// diagonal one only past two free side cells) is collision-free in the same grown map the visibility
// planner uses: the visibility path, the shortest there is, can never be longer.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/planning/grown_obstacles.h"
#include "engine/planning/path.h"
#include "engine/planning/planning_options.h"
#include "engine/geometry/pose2.h"

namespace selfloc::planning {

class GridPlanner {
 public:
  // The grid: `width` x `height` cells of `resolution` metres, cell (0, 0)'s lower-left corner at
  // `origin`. Throws InvalidArgument for bad options or sizes.
  GridPlanner(const GrownObstacles& obstacles, const Vec2& origin, double resolution, long width, long height,
              const GridPlannerOptions& options = {}, double tolerance = 1e-7);

  // Start and goal must lie in free cells (cellFree); otherwise, and when no path exists, found ==
  // false. The path runs start, the centres of its cells, goal.
  PlanResult plan(const Vec2& start, const Vec2& goal) const;

  bool cellFree(long x, long y) const {
    return x >= 0 && y >= 0 && x < width_ && y < height_ && !blocked_[static_cast<std::size_t>(y * width_ + x)];
  }
  bool pointInFreeCell(const Vec2& p) const;
  long width() const { return width_; }
  long height() const { return height_; }
  std::size_t freeCells() const;

 private:
  Vec2 origin_;
  double res_;
  long width_, height_;
  GridPlannerOptions options_;
  std::vector<std::uint8_t> blocked_;
};

// True when the closed square [lo, hi] meets the inside of the piece deeper than `tolerance`.
bool squareMeetsPiece(const ConvexPiece& piece, const Vec2& lo, const Vec2& hi, double tolerance);

}  // namespace selfloc::planning
