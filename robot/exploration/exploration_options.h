#pragma once
// The knobs of the closed-loop exploration simulation (paper section 2.3: with a goal it cannot
// reach, the robot explores until the whole environment is mapped).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "engine/planning/planning_options.h"
#include "engine/geometry/pose2.h"
#include "engine/grid/vote_grid.h"
#include "sensors/floorcam/floor_mapping.h"
#include "sensors/sim/floor_plan.h"
#include "sensors/sim/floorcam_render.h"

namespace selfloc::exploration {

// An obstacle that is not there at first (a person stepping in, a door closed behind the robot):
// part of the world once the robot has driven `after_m` metres.
struct AppearingBox {
  sim::Box box;
  double after_m = 0.0;
  // > 0: the box steps in front of the robot when it appears, while the robot drives: its centre
  // in_front_m + box.half_w ahead of the robot on its heading (its near face in_front_m away), turned
  // with it. 0: it appears where box says.
  double in_front_m = 0.0;
};

struct ExplorationOptions {
  double robot_width_m = 0.4;
  double resolution_m = 0.05;      // vote-grid cells (the paper's 5 cm)
  // The laser: a 180 degree fan (CARMEN layout) of `rays` rays, returns beyond sensor_range_m are
  // not seen (the ray is free out to that range).
  std::size_t rays = 181;
  double sensor_range_m = 5.0;
  double range_noise_m = 0.01;
  // Motion: a scan after every step_m driven or turn_step_rad turned in place.
  double step_m = 0.25;
  double turn_step_rad = 0.3490658503988659;  // 20 degrees
  double speed_mps = 0.5;                     // for the simulated clock
  double turn_rate_radps = 1.0;
  // Odometry noise, as in the laser simulator: a drive of d reads d * (1 + trans * N) and turns the
  // heading by drift * d; a turn of a reads a + rot * |a| * N.
  double odom_trans_noise = 0.02;
  double odom_rot_noise = 0.02;
  double odom_heading_drift = 0.001;
  // Localization: each scan registered (point to line, engine/point_map.h) on the returns of the last
  // `keyframes` key scans (one every keyframe_spacing_m or keyframe_turn_rad), starting from odometry.
  bool localize = true;
  std::size_t keyframes = 12;
  double keyframe_spacing_m = 0.5;
  double keyframe_turn_rad = 0.3490658503988659;
  double min_inlier_fraction = 0.5;  // a registration below this keeps the odometry pose
  // Re-planning: the obstacles and the path are rebuilt from the map after this many scans (the map
  // grows), and whenever the target is reached.
  std::size_t replan_every_scans = 6;
  // The range check ahead: a return closer than stop_distance_m in front, within the robot's width,
  // stops it; the returns there join the planner as an obstacle (incrementally) and it re-plans.
  double stop_distance_m = 0.5;
  // Frontiers: free cells next to unknown ones, in 8-connected groups of at least min_frontier_cells;
  // the robot drives to the nearest free place within robot_width_m / 2 + frontier_reach_m of one.
  std::size_t min_frontier_cells = 3;
  double frontier_reach_m = 0.4;
  // Budgets: the run stops after this much driving or this many scans.
  double max_distance_m = 1000.0;
  std::size_t max_scans = 20000;
  std::uint32_t seed = 1;
  // Obstacles for planning: as for a map, but unknown patches up to 0.05 m^2 in known free space (the
  // spaces between far rays) are specks, not walls, so they do not cut the robot off.
  planning::ObstacleOptions obstacles = [] {
    planning::ObstacleOptions o;
    o.min_obstacle_area_m2 = 0.05;
    return o;
  }();
  VoteGridOptions vote_grid;  // its resolution is replaced by resolution_m
  std::vector<AppearingBox> appearing;
  // The floor camera (paper section 2): every floor_camera_every_scans-th scan the camera's view is
  // rendered (sensors/sim, camera preset floor_camera_preset, floor floor_render), analyzed by the
  // floor-camera front end with the calibration it estimates at the start from rendered views of the
  // white square, and its mask voted into a vote grid of its own at the estimated pose. The planner
  // and the frontiers see both grids: a cell is an obstacle when either grid says so, free when the
  // laser's grid does, or when it has not seen the cell and the camera's has.
  bool floor_camera = false;
  std::string floor_camera_preset = "default";
  std::size_t floor_camera_every_scans = 2;
  sim::FloorRenderOptions floor_render = [] {
    sim::FloorRenderOptions r;
    r.supersampling = 1;  // a frame every other scan: the simulation's cost, not the camera's
    return r;
  }();
  // Only the near floor is voted, and only obstacles 9 pixels wide or more (tiles' grout lines near
  // the camera are thinner, boxes and walls at 1.5 m far wider). At the top rows of a frame (2-3 m ahead) a fine texture seen at a
  // grazing angle is sometimes taken for an obstacle, at a fixed distance from the robot, and a robot
  // that turns on the spot would draw a ring of such obstacles round itself.
  floorcam::FloorMappingOptions floor_mapping = [] {
    floorcam::FloorMappingOptions m;
    m.max_range_m = 1.5;
    m.min_obstacle_width_px = 21;
    return m;
  }();
  // Obstacles below the laser's plane (a low box, a step down): the laser does not see them, the
  // floor camera does (its renderer draws them like the plan's boxes).
  std::vector<sim::Box> low_boxes;
  void validate() const;  // throws InvalidArgument
};

}  // namespace selfloc::exploration
