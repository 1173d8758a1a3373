// Closed-loop exploration of the shipped office plan (data/office.plan): laser, noisy odometry,
// localization, vote-grid mapping, frontiers and the visibility planner, on coarse settings.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/error.h"
#include "robot/exploration/coverage.h"
#include "robot/exploration/explorer.h"
#include "sensors/sim/floor_plan.h"

namespace selfloc::exploration {
namespace {

ExplorationOptions coarse() {
  ExplorationOptions o;
  o.resolution_m = 0.1;
  o.rays = 91;
  o.sensor_range_m = 4.0;
  o.step_m = 0.4;
  o.turn_step_rad = degToRad(30);
  o.robot_width_m = 0.4;
  o.max_distance_m = 400;
  return o;
}

const sim::FloorPlan& office() {
  static const sim::FloorPlan plan = sim::readFloorPlan(std::string(SELFLOC_DATA_DIR) + "/office.plan");
  return plan;
}

TEST(ExplorationOffice, ReachesFullCoverageOfTheReachableArea) {
  const ExplorationOptions o = coarse();
  const ExplorationResult r = explore(office(), Pose2(1.5, 6, 0), o);
  std::printf("coverage %.4f ended %s scans %zu distance %.1f m seconds %.0f plans %zu stops %zu clearance %.3f "
              "max err %.3f plan %.2f ms\n",
              r.coverage, r.ended.c_str(), r.scans, r.distance_m, r.seconds, r.plans, r.stops, r.min_clearance_m,
              r.max_pose_error_m, r.plan_ms_median);
  EXPECT_EQ(r.ended, "explored");
  EXPECT_GE(r.coverage, 0.99);
  // The robot never touched a wall (its centre stays half its width away, less localization error).
  EXPECT_GT(r.min_clearance_m, o.robot_width_m / 2 - 0.1);
  ASSERT_GE(r.coverage_over_time.size(), 2u);
  for (std::size_t i = 1; i < r.coverage_over_time.size(); ++i)
    EXPECT_GE(r.coverage_over_time[i].seconds, r.coverage_over_time[i - 1].seconds);
}

TEST(ExplorationOffice, AnObstacleAppearingAheadStopsTheRobotAndItGoesAround) {
  ExplorationOptions o = coarse();
  // A box (a person) steps in front of the robot, 0.3 m ahead, once it has driven 3 m.
  sim::Box box;
  box.half_w = 0.2;
  box.half_h = 0.2;
  o.appearing.push_back({box, 3.0, 0.3});
  const ExplorationResult r = explore(office(), Pose2(1.5, 6, 0), o);
  std::printf("stops %zu coverage %.4f clearance %.3f incremental re-plan %.2f ms\n", r.stops, r.coverage,
              r.min_clearance_m, r.incremental_ms_median);
  EXPECT_GE(r.stops, 1u);
  EXPECT_GT(r.min_clearance_m, 0.05);  // it stopped short of the box (0.3 m ahead, stop distance 0.5 m)
  EXPECT_EQ(r.ended, "explored");
  EXPECT_GE(r.coverage, 0.95);
}

TEST(ExplorationOffice, BadInputIsAClearError) {
  ExplorationOptions o = coarse();
  EXPECT_THROW(explore(office(), Pose2(-5, 6, 0), o), InvalidArgument);   // off the plan
  EXPECT_THROW(explore(office(), Pose2(9.0, 2, 0), o), InvalidArgument);  // on a wall
  o.robot_width_m = -1;
  EXPECT_THROW(explore(office(), Pose2(1.5, 6, 0), o), InvalidArgument);
}

}  // namespace
}  // namespace selfloc::exploration

namespace selfloc::exploration {
namespace {
TEST(ExplorationCoverage, ReachableAreaIsTheRobotsPartOfTheFloor) {
  const sim::FloorPlan plan = sim::readFloorPlan(std::string(SELFLOC_DATA_DIR) + "/office.plan");
  const ReachableArea a = reachableArea(plan.obstacles({}), Vec2(1.5, 6), 0.4, 0.1);
  const auto at = [&](double x, double y) {
    const long cx = static_cast<long>(std::floor((x - a.origin.x()) / a.resolution));
    const long cy = static_cast<long>(std::floor((y - a.origin.y()) / a.resolution));
    return a.cells[static_cast<std::size_t>(cy * a.width + cx)] != 0;
  };
  EXPECT_TRUE(at(1.5, 6.0));    // the corridor
  EXPECT_TRUE(at(10.0, 2.5));   // the lab
  EXPECT_FALSE(at(9.0, 2.5));   // on the wall between kitchen and lab
  EXPECT_FALSE(at(10.0, 10.2)); // under the meeting table
  EXPECT_FALSE(at(19.5, 0.5));  // outside, beyond the cut corner
  // The floor is 20 x 12 m less the cut corner (6 m^2), the walls and the furniture.
  EXPECT_GT(a.count, 15000u);
  EXPECT_LT(a.count, 22000u);
}
}  // namespace
}  // namespace selfloc::exploration
