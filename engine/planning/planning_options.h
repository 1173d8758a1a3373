#pragma once
// The knobs of path planning on the vote grid (paper section 2.3), in one place: how obstacles are
// taken from the grid, how they are grown by half the robot's width, and how the planners search.
#include <cstddef>

namespace selfloc::planning {

// Obstacles from a grid (obstacle_polygons.h). The vote grid of a real log leaves specks (a chair leg,
// a mixed return, a cell two rays disagree on) and dotted walls (a wall seen at grazing incidence);
// planning on them as they are gives thousands of tiny polygons and gaps a robot cannot use anyway.
struct ObstacleOptions {
  // Unknown cells (never seen, or votes in between) count as obstacles: a robot navigating on a map
  // does not drive where nothing is known. Exploration plans the same way and drives to frontiers.
  bool unknown_is_obstacle = true;
  // Morphological closing (a square of (2 * closing_cells + 1) cells, dilated then eroded) joins
  // wall fragments up to 2 * closing_cells cells apart before anything else; it never removes an
  // obstacle cell. 1: dotted walls become solid, passages of 3 cells (15 cm) and wider are untouched.
  int closing_cells = 1;
  // Specks: 8-connected obstacle components smaller than this (square metres) are dropped. 0.01:
  // four cells at 5 cm; a wall a metre long is 20 cells or more.
  double min_obstacle_area_m2 = 0.01;
  // Enclosed free pockets (4-connected free cells no path leads out of) smaller than this are filled:
  // nothing the robot's footprint fits in, and each would be a ring of polygons to test.
  double min_hole_area_m2 = 0.1;
  // Smoothing: notches of the cell outline up to this deep (metres) are filled, so a staircase of
  // cells along a slanted or curved wall becomes the straight line over its outer corners (a 45
  // degree staircase of 5 cm cells has notches 3.5 cm deep). Only ever adds obstacle (the robot never
  // cuts into a cell); a wall along the grid keeps its exact line, and a concave curved wall comes
  // at most this much closer. A quarter-ring corridor 0.6 m wide of 5 cm cells: a robot 0.52 m wide
  // passes at 0.04 (62 graph vertices; 94 unsmoothed), not at 0.05 (31 vertices); 0.5 m passes at
  // up to 0.075.
  double smoothing_m = 0.04;
  void validate() const;  // throws InvalidArgument
};

// Growing (grown_obstacles.h): the Minkowski sum of the obstacles with a disc of half the robot's
// width (section 2.3: the width, not the length; the robot drives forward and keeps obstacles at its
// sides). Straight sides are offset by exactly the radius; round corners are polygons circumscribed
// to the arc, so the grown region always holds the exact one.
struct GrowOptions {
  double robot_width_m = 0.5;
  // Largest angle one circumscribed edge covers at a corner: a right-angle corner gets
  // ceil(90 / 22.5) = 4 vertices, each at most radius * (1 / cos(11.25 deg) - 1) = 2% of the
  // radius out from the exact arc.
  double max_arc_step_rad = 0.39269908169872414;  // 22.5 degrees
  void validate() const;  // throws InvalidArgument
};

// The visibility-graph planner (visibility_planner.h).
struct VisibilityOptions {
  // Side of the square buckets that index the grown pieces for segment tests (metres).
  double bucket_m = 0.5;
  // A segment is blocked when it enters a grown piece deeper than this (metres): paths run along
  // the grown boundaries and touch them at their vertices, and rounding must not block them.
  double contact_tolerance_m = 1e-7;
  void validate() const;  // throws InvalidArgument
};

// The 8-connected grid A* baseline (grid_planner.h), the way grid planners such as nav2's plan: on
// the cells of the same grid, a cell free when no grown obstacle covers any part of it.
struct GridPlannerOptions {
  std::size_t max_expansions = 50'000'000;  // a search that expands more cells gives up
  void validate() const;  // throws InvalidArgument
};

}  // namespace selfloc::planning
