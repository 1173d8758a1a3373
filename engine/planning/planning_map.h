#pragma once
// A grid made plannable: its obstacles as filtered, smoothed polygons (obstacle_polygons.h), grown by
// half the robot's width (grown_obstacles.h), with the checks a start or a goal must pass.
#include <string>
#include <vector>

#include "engine/error.h"
#include "engine/grid/occupancy_grid.h"
#include "engine/planning/grown_obstacles.h"
#include "engine/planning/obstacle_polygons.h"
#include "engine/planning/planning_options.h"

namespace selfloc::planning {

struct PlanningMap {
  OccupancyGrid grid;       // the input
  ObstacleMask mask;        // the filtered obstacle cells (with its margin)
  std::vector<Ring> rings;  // their smoothed outlines
  GrownObstacles grown;
  ObstacleStats stats;
};

// Throws InvalidArgument for bad options or an invalid grid.
PlanningMap buildPlanningMap(const OccupancyGrid& grid, const ObstacleOptions& obstacles, const GrowOptions& grow);

// Throws InvalidArgument with a message that names `what` ("start", "goal") and says why, when p is
// off the map (outside the grid), in an obstacle cell of the filtered mask (or an unknown cell, when
// unknown counts as an obstacle), or nearer an obstacle than the robot's half width (inside the
// grown obstacles, as `point_free` says).
template <class PointFree>
void checkEndpoint(const PlanningMap& map, const Vec2& p, const std::string& what, PointFree&& point_free);

std::string formatPoint(const Vec2& p);

// ---- implementation ----
void checkEndpointCells(const PlanningMap& map, const Vec2& p, const std::string& what);
template <class PointFree>
void checkEndpoint(const PlanningMap& map, const Vec2& p, const std::string& what, PointFree&& point_free) {
  checkEndpointCells(map, p, what);
  if (!point_free(p))
    throw InvalidArgument(what + " " + formatPoint(p) + " is closer than half the robot's width (" +
                          std::to_string(map.grown.radius_m) + " m) to an obstacle: the robot does not fit there");
}

}  // namespace selfloc::planning
