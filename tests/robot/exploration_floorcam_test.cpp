// Closed-loop exploration with the floor camera (paper section 2): a box below the laser's plane is
// invisible to the laser and seen by the camera, so only with the camera does the robot's map hold it
// and its paths keep clear of it. A small room on coarse settings, so that the rendered frames stay few.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/error.h"
#include "robot/exploration/explorer.h"
#include "sensors/sim/floor_plan.h"

namespace selfloc::exploration {
namespace {

// A corridor 12 m x 2 m, longer than the laser's range, so the robot must drive down it; the low box
// in its middle leaves 0.7 m on either side.
sim::FloorPlan room() {
  sim::FloorPlan p;
  const Vec2 c[4] = {{0, 0}, {12, 0}, {12, 2}, {0, 2}};
  for (int k = 0; k < 4; ++k) p.walls.push_back(Segment{c[k], c[(k + 1) % 4]});
  return p;
}

sim::Box lowBox() {
  sim::Box b;
  b.center = Vec2(6.0, 1.0);
  b.half_w = 0.3;
  b.half_h = 0.3;
  return b;
}

ExplorationOptions options(bool camera) {
  ExplorationOptions o;
  o.resolution_m = 0.1;
  o.rays = 91;
  o.sensor_range_m = 4.0;
  o.step_m = 0.4;
  o.turn_step_rad = degToRad(30);
  o.robot_width_m = 0.4;
  o.max_distance_m = 100;
  o.floor_camera = camera;
  o.floor_camera_every_scans = 2;
  o.low_boxes = {lowBox()};
  return o;
}

// Obstacle cells of the robot's map (laser, and camera when it has one) on the low box: inside it or
// within a cell of its sides (the camera sees the contact of the faces it looks at).
std::size_t obstacleCellsOnTheBox(const ExplorationResult& r, bool camera) {
  const OccupancyGrid g = fusedOccupancy(r.map, camera ? &r.floor_map : nullptr);
  const sim::Box b = lowBox();
  std::size_t n = 0;
  for (long y = 0; y < g.height; ++y)
    for (long x = 0; x < g.width; ++x) {
      const Vec2 p = g.cellCenter(x, y) - b.center;
      if (std::abs(p.x()) <= b.half_w + 0.1 && std::abs(p.y()) <= b.half_h + 0.1 && g.at(x, y) == CellState::Obstacle) ++n;
    }
  return n;
}

TEST(ExplorationFloorCamera, OnlyTheCameraSeesABoxBelowTheLaserAndThePathsKeepClearOfIt) {
  const ExplorationResult laser = explore(room(), Pose2(1.0, 1.0, 0), options(false));
  const ExplorationResult both = explore(room(), Pose2(1.0, 1.0, 0), options(true));
  std::printf("laser only: %zu scans, coverage %.3f, %zu obstacle cells on the box, closest approach %.3f m\n",
              laser.scans, laser.coverage, obstacleCellsOnTheBox(laser, false), laser.min_low_box_clearance_m);
  std::printf("with camera: %zu scans, %zu frames, calibration error %.4f m, coverage %.3f, %zu obstacle cells on "
              "the box, closest approach %.3f m\n",
              both.scans, both.floor_frames, both.floor_calib_err_m, both.coverage, obstacleCellsOnTheBox(both, true),
              both.min_low_box_clearance_m);
  EXPECT_EQ(obstacleCellsOnTheBox(laser, false), 0u);  // the laser's rays pass over it
  EXPECT_EQ(both.ended, "explored");
  EXPECT_GE(both.coverage, 0.95);
  EXPECT_GT(both.floor_frames, 10u);
  EXPECT_LT(both.floor_calib_err_m, 0.01);  // CAMERA.md's acceptance
  EXPECT_GE(obstacleCellsOnTheBox(both, true), 3u);
  // The robot's centre stayed outside the box by half its width, less the localization error.
  EXPECT_GT(both.min_low_box_clearance_m, options(true).robot_width_m / 2 - 0.1);
}

TEST(ExplorationFloorCamera, BadFloorCameraOptionsAreErrors) {
  ExplorationOptions o = options(true);
  o.floor_camera_every_scans = 0;
  EXPECT_THROW(o.validate(), InvalidArgument);
  o = options(true);
  o.floor_mapping.min_obstacle_width_px = 0;
  EXPECT_THROW(o.validate(), InvalidArgument);
  o = options(true);
  o.low_boxes[0].half_w = -1;
  EXPECT_THROW(o.validate(), InvalidArgument);
  o = options(true);
  o.floor_camera_preset = "no such camera";
  EXPECT_THROW(explore(room(), Pose2(1.0, 1.0, 0), o), InvalidArgument);
}

}  // namespace
}  // namespace selfloc::exploration
