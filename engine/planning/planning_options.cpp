#include "engine/planning/planning_options.h"

#include <cmath>
#include <numbers>
#include <string>

#include "engine/error.h"

namespace selfloc::planning {
namespace {
void require(bool ok, const std::string& what) {
  if (!ok) throw InvalidArgument(what);
}
}  // namespace

void ObstacleOptions::validate() const {
  require(closing_cells >= 0 && closing_cells <= 50, "ObstacleOptions.closing_cells must be in [0, 50]");
  require(std::isfinite(min_obstacle_area_m2) && min_obstacle_area_m2 >= 0,
          "ObstacleOptions.min_obstacle_area_m2 must be finite and >= 0");
  require(std::isfinite(min_hole_area_m2) && min_hole_area_m2 >= 0,
          "ObstacleOptions.min_hole_area_m2 must be finite and >= 0");
  require(std::isfinite(smoothing_m) && smoothing_m >= 0, "ObstacleOptions.smoothing_m must be finite and >= 0");
}

void GrowOptions::validate() const {
  require(std::isfinite(robot_width_m) && robot_width_m > 0 && robot_width_m < 100,
          "robot width must be finite, > 0 and < 100 m (GrowOptions.robot_width_m)");
  require(std::isfinite(max_arc_step_rad) && max_arc_step_rad >= 0.01 && max_arc_step_rad <= std::numbers::pi / 2,
          "GrowOptions.max_arc_step_rad must be in [0.01, pi/2]");
}

void VisibilityOptions::validate() const {
  require(std::isfinite(bucket_m) && bucket_m > 0, "VisibilityOptions.bucket_m must be finite and > 0");
  require(std::isfinite(contact_tolerance_m) && contact_tolerance_m >= 0 && contact_tolerance_m < 0.01,
          "VisibilityOptions.contact_tolerance_m must be in [0, 0.01)");
}

void GridPlannerOptions::validate() const {
  require(max_expansions > 0, "GridPlannerOptions.max_expansions must be > 0");
}

}  // namespace selfloc::planning
