#pragma once
// A closed-loop exploration run in a simulated floor plan (paper section 2.3): the robot scans with
// the simulated laser, dead-reckons with noisy odometry, localizes each scan on its last key scans,
// votes the scan into the map, and drives to the nearest frontier along the visibility-graph path
// through the grown obstacles of the map it has so far, re-planning as the map grows. A return that
// appears in front of it on its path (the range check ahead that stands in for the paper's sonar)
// stops it; the returns there are added to the planner as an obstacle, incrementally, and it
// switches to another path. The run ends when no frontier it can reach is left.
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "engine/grid/occupancy_grid.h"
#include "engine/grid/vote_grid.h"
#include "robot/exploration/exploration_options.h"
#include "sensors/sim/floor_plan.h"

namespace selfloc::exploration {

struct CoverageSample {
  double seconds = 0.0;     // simulated clock
  double distance_m = 0.0;  // driven so far
  double coverage = 0.0;
};

struct ExplorationResult {
  VoteGrid map;
  std::vector<Pose2> estimate;  // the robot's own pose at each scan (the map's frame)
  std::vector<Pose2> truth;     // the true pose at each scan
  std::vector<Vec2> last_path;  // the last path planned
  std::vector<CoverageSample> coverage_over_time;  // every 4 scans and at the end
  // Of the reachable area (coverage.h), at the end: the cells the robot's scans have seen free, voted
  // at the true poses, so the figure measures the exploration, not the localization.
  double coverage = 0.0;
  // How well the robot's own map (voted at its estimated poses) agrees with that: freeCellIoU.
  double map_free_iou = 0.0;
  VoteGrid floor_map;          // the floor camera's masks at the estimated poses (floor_camera)
  std::size_t floor_frames = 0;  // camera frames analyzed
  double floor_calib_err_m = 0;  // the estimated calibration's largest floor error within 2 m (CAMERA.md)
  double min_low_box_clearance_m = 0;  // true robot centre to the nearest low box (infinity: none)
  VoteGrid seen;               // the scans voted at the true poses
  std::vector<Vec2> unseen;    // centres of the reachable cells `seen` does not hold as free
  double seconds = 0.0;
  double distance_m = 0.0;
  std::size_t scans = 0, plans = 0, stops = 0, targets = 0;
  std::string ended;            // "explored", "distance budget", "scan budget"
  double min_clearance_m = 0.0;     // true robot centre to the nearest true obstacle, over the run
  double max_pose_error_m = 0.0;    // |estimate - truth| over the run
  double final_pose_error_m = 0.0;
  double plan_ms_median = 0.0;      // visibility-graph build + A* per re-plan
  double incremental_ms_median = 0.0;  // addObstacles + A* after a stop
  std::size_t reachable_cells = 0;
};

// What the planner and the frontiers see: the laser's grid, with the floor camera's obstacles on top
// and its free floor where the laser has not looked (`floor` null: the laser's grid).
OccupancyGrid fusedOccupancy(const VoteGrid& laser, const VoteGrid* floor);

// Runs from `start` (true pose = believed pose at the start). Throws InvalidArgument for bad options or
// a start where the robot does not fit. `progress(scans, coverage)` is called every few scans.
ExplorationResult explore(const sim::FloorPlan& plan, const Pose2& start, const ExplorationOptions& options,
                          const std::function<void(std::size_t, double)>& progress = {});

}  // namespace selfloc::exploration
