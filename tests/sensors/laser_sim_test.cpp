// The laser simulator (sensors/sim/laser_sim.h): ray casting against hand-computed rooms, and logs
// driven along a route.
#include "sensors/sim/laser_sim.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <numbers>
#include <string>

#include "engine/error.h"

namespace selfloc::sim {
namespace {

constexpr double kPi = std::numbers::pi;

LaserSimOptions exactOptions() {
  LaserSimOptions o;
  o.range_noise = 0.0;
  return o;
}

// A closed rectangular room [0, w] x [0, h].
std::vector<Segment> room(double w, double h) {
  return {{{0, 0}, {w, 0}}, {{w, 0}, {w, h}}, {{w, h}, {0, h}}, {{0, h}, {0, 0}}};
}

// Distance from `p` along world direction `a` to the walls of the room [0, w] x [0, h] (p inside).
double roomDistance(const Vec2& p, double a, double w, double h) {
  const double dx = std::cos(a), dy = std::sin(a);
  double t = INFINITY;
  if (dx > 1e-15) t = std::min(t, (w - p.x()) / dx);
  if (dx < -1e-15) t = std::min(t, -p.x() / dx);
  if (dy > 1e-15) t = std::min(t, (h - p.y()) / dy);
  if (dy < -1e-15) t = std::min(t, -p.y() / dy);
  return t;
}

FloorPlan officePlan() { return readFloorPlan(SELFLOC_DATA_DIR "/office.plan"); }

// ---------------------------------------------------------------------------------------------- castScan

TEST(LaserSimCast, FanAndLimitsFollowCarmen) {
  const auto scan = castScan(room(4, 6), Pose2(1, 2, 0), exactOptions(), 0);
  ASSERT_EQ(scan.size(), 361u);
  EXPECT_NEAR(scan.angle_min, -kPi / 2, 1e-15);
  EXPECT_NEAR(scan.angle_increment, kPi / 360, 1e-15);
  EXPECT_NEAR(scan.angle(360), kPi / 2, 1e-12);
  EXPECT_DOUBLE_EQ(scan.range_min, 0.05);
  EXPECT_DOUBLE_EQ(scan.range_max, 40.0);

  LaserSimOptions even = exactOptions();
  even.rays = 180;
  const auto scan180 = castScan(room(4, 6), Pose2(1, 2, 0), even, 0);
  ASSERT_EQ(scan180.size(), 180u);
  EXPECT_NEAR(scan180.angle_increment, kPi / 180, 1e-15);
}

TEST(LaserSimCast, AheadLeftAndRightReadTheExactWallDistance) {
  // A 4 m x 6 m room; the robot at (1, 2) faces +y: 4 m ahead, 1 m to its left (-x), 3 m to its right.
  const auto scan = castScan(room(4, 6), Pose2(1, 2, kPi / 2), exactOptions(), 7);
  EXPECT_NEAR(scan.ranges[180], 4.0, 1e-12);  // straight ahead
  EXPECT_NEAR(scan.ranges[360], 1.0, 1e-12);  // +90 degrees: left
  EXPECT_NEAR(scan.ranges[0], 3.0, 1e-12);    // -90 degrees: right
  // And the same robot facing +x: 3 m ahead, 4 m left (+y), 2 m right (-y).
  const auto east = castScan(room(4, 6), Pose2(1, 2, 0), exactOptions(), 7);
  EXPECT_NEAR(east.ranges[180], 3.0, 1e-12);
  EXPECT_NEAR(east.ranges[360], 4.0, 1e-12);
  EXPECT_NEAR(east.ranges[0], 2.0, 1e-12);
}

TEST(LaserSimCast, EveryRayMatchesTheAnalyticDistance) {
  for (const Pose2& pose : {Pose2(1, 2, 0.3), Pose2(3.2, 5.1, -2.0), Pose2(0.5, 0.5, kPi), Pose2(2, 3, 1.0)}) {
    const auto scan = castScan(room(4, 6), pose, exactOptions(), 1);
    for (std::size_t k = 0; k < scan.size(); ++k) {
      ASSERT_NEAR(scan.ranges[k], roomDistance(pose.translation(), pose.theta + scan.angle(k), 4, 6), 1e-9)
          << "ray " << k;
      ASSERT_TRUE(scan.valid(k));
    }
  }
}

TEST(LaserSimCast, NearestHitWinsAndBoxesBlock) {
  FloorPlan plan;
  plan.walls = room(10, 10);
  Box box;
  box.center = Vec2(7, 5);
  box.half_w = 0.5;
  box.half_h = 0.5;
  box.yaw = kPi / 4;  // a diamond: its nearest corner is at x = 7 - sqrt(0.5)
  plan.boxes.push_back(box);
  const auto scan = castScan(plan.obstacles({}), Pose2(2, 5, 0), exactOptions(), 0);
  EXPECT_NEAR(scan.ranges[180], 5.0 - std::sqrt(0.5), 1e-9);
  EXPECT_NEAR(scan.ranges[360], 5.0, 1e-12);  // the wall at y = 10
  // Obstacle order does not matter.
  auto reversed = plan.obstacles({});
  std::reverse(reversed.begin(), reversed.end());
  EXPECT_EQ(castScan(reversed, Pose2(2, 5, 0), exactOptions(), 0).ranges, scan.ranges);
}

TEST(LaserSimCast, RaysOutThroughAnOpenDoorReadTheSentinel) {
  // The room's wall ahead (y = 6) has a doorway at x 0.5-1.5; beyond it there is nothing.
  FloorPlan plan;
  plan.walls = {{{0, 0}, {4, 0}}, {{4, 0}, {4, 6}}, {{4, 6}, {1.5, 6}}, {{0.5, 6}, {0, 6}}, {{0, 6}, {0, 0}}};
  plan.doors.push_back({"exit", {{0.5, 6}, {1.5, 6}}});
  const Pose2 pose(1, 2, kPi / 2);
  const auto open = castScan(plan.obstacles({}), pose, exactOptions(), 0);
  EXPECT_DOUBLE_EQ(open.ranges[180], 50.0);  // max_range + 10
  EXPECT_FALSE(open.valid(180));
  const auto closed = castScan(plan.obstacles({"exit"}), pose, exactOptions(), 0);
  EXPECT_NEAR(closed.ranges[180], 4.0, 1e-12);
  EXPECT_TRUE(closed.valid(180));
  // Only rays through the doorway change.
  for (std::size_t k = 0; k < open.size(); ++k) {
    const double a = pose.theta + open.angle(k);
    const double x_at_door = 1.0 + 4.0 * std::cos(a) / std::sin(a);
    if (std::sin(a) > 0 && x_at_door > 0.5 + 1e-6 && x_at_door < 1.5 - 1e-6) {
      EXPECT_DOUBLE_EQ(open.ranges[k], 50.0) << k;
    } else if (std::sin(a) <= 0 || x_at_door < 0.5 - 1e-6 || x_at_door > 1.5 + 1e-6) {
      EXPECT_DOUBLE_EQ(open.ranges[k], closed.ranges[k]) << k;
    }
  }
}

TEST(LaserSimCast, WallsBeyondMaxRangeReadTheSentinel) {
  LaserSimOptions o = exactOptions();
  o.max_range = 3.5;
  const auto scan = castScan(room(4, 6), Pose2(1, 2, kPi / 2), o, 0);
  EXPECT_DOUBLE_EQ(scan.ranges[180], 13.5);  // the wall 4 m ahead is out of range
  EXPECT_NEAR(scan.ranges[360], 1.0, 1e-12);
  EXPECT_NEAR(scan.ranges[0], 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(scan.range_max, 3.5);
}

TEST(LaserSimCast, RangeNoiseIsGaussianAndSeeded) {
  LaserSimOptions o;  // range_noise 0.01
  const Pose2 pose(1.3, 2.7, 0.4);
  const auto a = castScan(room(4, 6), pose, o, 5);
  const auto b = castScan(room(4, 6), pose, o, 5);
  const auto c = castScan(room(4, 6), pose, o, 6);
  EXPECT_EQ(a.ranges, b.ranges);
  EXPECT_NE(a.ranges, c.ranges);
  double sum = 0, sum2 = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double e = a.ranges[k] - roomDistance(pose.translation(), pose.theta + a.angle(k), 4, 6);
    sum += e;
    sum2 += e * e;
  }
  const double n = static_cast<double>(a.size());
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_LT(std::abs(mean), 0.003);  // 5 sigma of the mean of 361 draws is 0.0026
  EXPECT_NEAR(sd, 0.01, 0.002);
}

// Every ray against every segment, no shortcuts: what castScan's angular culling must reproduce.
std::vector<double> bruteForce(const std::vector<Segment>& obstacles, const Pose2& pose, const laser::LaserScan& fan,
                               double max_range) {
  std::vector<double> out(fan.size(), max_range + 10.0);
  for (std::size_t k = 0; k < fan.size(); ++k) {
    const double a = pose.theta + fan.angle(k);
    const Vec2 d(std::cos(a), std::sin(a));
    double best = INFINITY;
    for (const auto& s : obstacles) {
      const Vec2 e = s.b - s.a, w = s.a - pose.translation();
      const double den = d.x() * e.y() - d.y() * e.x();
      if (std::abs(den) < 1e-15) continue;
      const double t = (w.x() * e.y() - w.y() * e.x()) / den;
      const double u = (w.x() * d.y() - w.y() * d.x()) / den;
      if (t > 0 && u >= -1e-9 && u <= 1 + 1e-9) best = std::min(best, t);
    }
    if (best <= max_range) out[k] = best;
  }
  return out;
}

TEST(LaserSimCast, MatchesBruteForceAlongTheOfficeRoute) {
  const FloorPlan plan = officePlan();
  const auto obstacles = plan.obstacles({"office_w", "office_e"});
  LaserSimOptions o = exactOptions();
  o.closed_doors_per_pass = {{"office_w", "office_e"}};
  const auto log = simulateLog(plan, o);
  for (const double max_range : {40.0, 4.0}) {
    o.max_range = max_range;
    for (std::size_t i = 0; i < log.scans.size(); i += 7) {
      const auto scan = castScan(obstacles, log.scans[i].pose, o, 0);
      const auto expected = bruteForce(obstacles, log.scans[i].pose, scan, max_range);
      for (std::size_t k = 0; k < scan.size(); ++k) {
        ASSERT_NEAR(scan.ranges[k], expected[k], 1e-9) << "scan " << i << " ray " << k << " max " << max_range;
      }
    }
  }
}

TEST(LaserSimCast, BadOptionsThrow) {
  LaserSimOptions o;
  o.rays = 1;
  EXPECT_THROW(castScan(room(4, 6), Pose2(), o, 0), InvalidArgument);
  o = LaserSimOptions();
  o.max_range = 0;
  EXPECT_THROW(castScan(room(4, 6), Pose2(), o, 0), InvalidArgument);
  o = LaserSimOptions();
  o.range_noise = -1;
  EXPECT_THROW(castScan(room(4, 6), Pose2(), o, 0), InvalidArgument);
}

// ------------------------------------------------------------------------------------------- simulateLog

TEST(LaserSimLog, ScansAreSpacedAlongTheRouteAndTurnsAreSampled) {
  const LaserSimOptions o;
  const FloorPlan plan = officePlan();
  const auto log = simulateLog(plan, o);
  ASSERT_GT(log.scans.size(), 300u);
  std::size_t at_spacing = 0, shorter = 0, turning = 0;
  for (std::size_t i = 1; i < log.scans.size(); ++i) {
    const Pose2& p = log.scans[i - 1].pose;
    const Pose2& q = log.scans[i].pose;
    const double d = (q.translation() - p.translation()).norm();
    const double turn = std::abs(wrapAngle(q.theta - p.theta));
    ASSERT_LE(d, o.scan_spacing + 1e-9) << i;
    ASSERT_LE(turn, degToRad(15.0) + 1e-9) << i;
    ASSERT_TRUE(d < 1e-12 || turn < 1e-12) << "drives straight or turns in place, scan " << i;
    if (std::abs(d - o.scan_spacing) < 1e-9) ++at_spacing;
    if (d > 1e-12 && std::abs(d - o.scan_spacing) >= 1e-9) ++shorter;
    if (turn > 1e-12) ++turning;
    ASSERT_GT(log.scans[i].stamp, log.scans[i - 1].stamp);
  }
  // Drives shorter than scan_spacing only end at a waypoint where the robot turns (or the route's end).
  EXPECT_GT(at_spacing, 300u);
  EXPECT_LE(shorter, plan.waypoints.size());
  EXPECT_GT(turning, 40u);
}

TEST(LaserSimLog, RoutePassesEachWaypoint) {
  const FloorPlan plan = officePlan();
  const LaserSimOptions o;
  const auto log = simulateLog(plan, o);
  EXPECT_NEAR((log.scans.front().pose.translation() - plan.waypoints.front()).norm(), 0.0, 1e-12);
  for (const auto& w : plan.waypoints) {
    double nearest = INFINITY;
    for (const auto& s : log.scans) nearest = std::min(nearest, (s.pose.translation() - w).norm());
    EXPECT_LE(nearest, o.scan_spacing / 2 + 1e-9) << w.transpose();
  }
  // The route length from the reference poses is the plan's polyline (about 92 m).
  double length = 0;
  for (std::size_t i = 1; i < log.scans.size(); ++i) {
    length += (log.scans[i].pose.translation() - log.scans[i - 1].pose.translation()).norm();
  }
  double polyline = 0;
  for (std::size_t i = 1; i < plan.waypoints.size(); ++i) {
    polyline += (plan.waypoints[i] - plan.waypoints[i - 1]).norm();
  }
  EXPECT_NEAR(length, polyline, 1e-6);
  // Stamps: driving at speed, turning in place at turn_rate.
  double turned = 0;
  for (std::size_t i = 1; i < log.scans.size(); ++i) {
    turned += std::abs(wrapAngle(log.scans[i].pose.theta - log.scans[i - 1].pose.theta));
  }
  EXPECT_NEAR(log.scans.back().stamp - log.scans.front().stamp, polyline / o.speed + turned / o.turn_rate, 1e-6);
}

TEST(LaserSimLog, IsBitIdenticalAcrossRunsAndSeedsMatter) {
  LaserSimOptions o;
  o.passes = 2;
  o.closed_doors_per_pass = {{"office_w"}, {}};
  const FloorPlan plan = officePlan();
  const auto a = simulateLog(plan, o);
  const auto b = simulateLog(plan, o);
  ASSERT_EQ(a.scans.size(), b.scans.size());
  ASSERT_EQ(a.odom.size(), b.odom.size());
  for (std::size_t i = 0; i < a.scans.size(); ++i) {
    ASSERT_EQ(a.scans[i].pose.x, b.scans[i].pose.x);
    ASSERT_EQ(a.scans[i].pose.y, b.scans[i].pose.y);
    ASSERT_EQ(a.scans[i].pose.theta, b.scans[i].pose.theta);
    ASSERT_EQ(a.scans[i].odom.x, b.scans[i].odom.x);
    ASSERT_EQ(a.scans[i].odom.y, b.scans[i].odom.y);
    ASSERT_EQ(a.scans[i].odom.theta, b.scans[i].odom.theta);
    ASSERT_EQ(a.scans[i].stamp, b.scans[i].stamp);
    ASSERT_EQ(a.scans[i].scan.ranges, b.scans[i].scan.ranges);
    ASSERT_EQ(a.odom[i].stamp, b.odom[i].stamp);
  }
  EXPECT_EQ(a.largest_range, b.largest_range);

  o.seed = 2;
  const auto c = simulateLog(plan, o);
  ASSERT_EQ(c.scans.size(), a.scans.size());  // the route does not depend on the seed ...
  EXPECT_EQ(c.scans.back().pose.x, a.scans.back().pose.x);
  EXPECT_NE(c.scans.back().odom.x, a.scans.back().odom.x);  // ... the noise does
  EXPECT_NE(c.scans[10].scan.ranges, a.scans[10].scan.ranges);
}

TEST(LaserSimLog, OdometryDriftsButBoundedly) {
  const LaserSimOptions o;
  const auto log = simulateLog(officePlan(), o);
  // Per increment between scans: the odometry's relative motion is the truth's within a few sigma.
  double total_turn = 0;
  for (std::size_t i = 1; i < log.scans.size(); ++i) {
    const Pose2 truth = relativePose(log.scans[i - 1].pose, log.scans[i].pose);
    const Pose2 odom = relativePose(log.scans[i - 1].odom, log.scans[i].odom);
    const double dist = std::hypot(truth.x, truth.y);
    const double turn = std::abs(truth.theta);
    total_turn += turn;
    ASSERT_LE(std::abs(std::hypot(odom.x, odom.y) - dist), 6 * o.odom_trans_noise * dist + 1e-12) << i;
    ASSERT_LE(std::abs(wrapAngle(odom.theta - truth.theta)),
              6 * o.odom_rot_noise * turn + o.odom_heading_drift * dist + 1e-12)
        << i;
  }
  EXPECT_GT(total_turn, 4 * kPi);
  // Over the whole route: visibly off, but not lost.
  const PoseError end = poseError(log.scans.back().pose, log.scans.back().odom);
  EXPECT_GT(end.trans, 0.05);
  EXPECT_LT(end.trans, 10.0);
  EXPECT_GT(end.rot, 1e-3);
  EXPECT_LT(end.rot, 0.6);
  EXPECT_EQ(poseError(log.scans.front().pose, log.scans.front().odom).trans, 0.0);  // starts at the truth
  std::cout << "[ info     ] odometry at the end of the route: " << end.trans << " m, " << radToDeg(end.rot)
            << " deg off the truth\n";
}

TEST(LaserSimLog, NoiselessOdometryIsTheTruth) {
  LaserSimOptions o;
  o.odom_trans_noise = 0;
  o.odom_rot_noise = 0;
  o.odom_heading_drift = 0;
  const auto log = simulateLog(officePlan(), o);
  for (const auto& s : log.scans) {
    const PoseError e = poseError(s.pose, s.odom);
    ASSERT_LT(e.trans, 1e-9);
    ASSERT_LT(e.rot, 1e-9);
  }
}

TEST(LaserSimLog, OneOdomReadingPerScanJustBeforeIt) {
  const LaserSimOptions o;
  const auto log = simulateLog(officePlan(), o);
  ASSERT_EQ(log.odom.size(), log.scans.size());
  for (std::size_t i = 0; i < log.scans.size(); ++i) {
    const auto& s = log.scans[i];
    const auto& r = log.odom[i];
    ASSERT_LT(r.stamp, s.stamp);
    ASSERT_GT(r.stamp, s.stamp - 0.05);
    ASSERT_EQ(r.odom.x, s.odom.x);
    ASSERT_EQ(r.odom.theta, s.odom.theta);
    ASSERT_EQ(s.scan.stamp, s.stamp);
    ASSERT_TRUE(r.tv == 0.0 || r.tv == o.speed);
    if (i > 0) {
      ASSERT_GT(r.stamp, log.odom[i - 1].stamp);
    }
  }
  // Driving steps take distance / speed.
  for (std::size_t i = 1; i < log.scans.size(); ++i) {
    const double d = (log.scans[i].pose.translation() - log.scans[i - 1].pose.translation()).norm();
    if (d > 1e-9) {
      ASSERT_NEAR(log.scans[i].stamp - log.scans[i - 1].stamp, d / o.speed, 1e-9);
    }
  }
}

TEST(LaserSimLog, LogMetadata) {
  const LaserSimOptions o;
  const auto log = simulateLog(officePlan(), o);
  EXPECT_EQ(log.frontlaser_offset, 0.0);
  ASSERT_TRUE(log.max_range.has_value());
  EXPECT_EQ(*log.max_range, o.max_range);
  double largest = 0;
  for (const auto& s : log.scans) {
    ASSERT_EQ(s.scan.size(), o.rays);
    for (const double r : s.scan.ranges) {
      ASSERT_GE(r, 0.0);
      largest = std::max(largest, r);
    }
  }
  EXPECT_EQ(log.largest_range, largest);
  EXPECT_LT(largest, 25.0);  // the office is closed: every ray hits a wall within its 23 m diagonal
}

TEST(LaserSimLog, DoorStatesChangeBetweenPasses) {
  // A 4 m x 6 m room with a doorway in its east wall; the robot drives up and down the room's middle.
  FloorPlan plan;
  plan.walls = {{{0, 0}, {4, 0}}, {{4, 0}, {4, 2.5}}, {{4, 3.5}, {4, 6}}, {{4, 6}, {0, 6}}, {{0, 6}, {0, 0}}};
  plan.doors.push_back({"east", {{4, 2.5}, {4, 3.5}}});
  plan.waypoints = {{2, 1}, {2, 5}, {2, 1}};
  LaserSimOptions o = exactOptions();
  o.passes = 2;
  o.closed_doors_per_pass = {{"east"}, {}};
  const auto log = simulateLog(plan, o);

  // Scans at (2, 3) facing +y in each pass: their right-hand ray (-90 degrees, +x) crosses the doorway.
  std::vector<std::size_t> at_door;
  for (std::size_t i = 0; i < log.scans.size(); ++i) {
    const Pose2& p = log.scans[i].pose;
    if ((p.translation() - Vec2(2, 3)).norm() < 1e-9 && std::abs(p.theta - kPi / 2) < 1e-9) at_door.push_back(i);
  }
  ASSERT_EQ(at_door.size(), 2u);  // one per pass
  EXPECT_NEAR(log.scans[at_door[0]].scan.ranges[0], 2.0, 1e-12);  // pass 0: door closed
  EXPECT_DOUBLE_EQ(log.scans[at_door[1]].scan.ranges[0], 50.0);   // pass 1: open, nothing beyond
  EXPECT_NEAR(log.scans[at_door[0]].scan.ranges[360], 2.0, 1e-12);  // the west wall, both passes
  EXPECT_NEAR(log.scans[at_door[1]].scan.ranges[360], 2.0, 1e-12);
  EXPECT_EQ(log.largest_range, 50.0);

  // The office too: office_w closed in pass 0 and open in pass 1 changes what the corridor scans see.
  LaserSimOptions office;
  office.passes = 2;
  office.closed_doors_per_pass = {{"office_w"}, {}};
  const auto olog = simulateLog(officePlan(), office);
  // Pair each pass-0 scan with the pass-1 scan taken at the same pose (the route is a closed loop).
  std::size_t pairs = 0, changed = 0;
  for (std::size_t i = 0; i < olog.scans.size(); ++i) {
    const auto& s0 = olog.scans[i];
    for (std::size_t j = i + 1; j < olog.scans.size(); ++j) {
      const auto& s1 = olog.scans[j];
      if ((s0.pose.translation() - s1.pose.translation()).norm() > 1e-9 ||
          std::abs(wrapAngle(s0.pose.theta - s1.pose.theta)) > 1e-9) {
        continue;
      }
      ++pairs;
      for (std::size_t k = 0; k < s0.scan.size(); ++k) {
        if (s1.scan.ranges[k] - s0.scan.ranges[k] > 0.5) {  // door open in pass 1: the ray sees farther
          ++changed;
          break;
        }
      }
      break;
    }
  }
  EXPECT_GT(pairs, 300u);
  EXPECT_GT(changed, 5u);
}

TEST(LaserSimLog, RejectsRoutesThroughObstaclesAndBadOptions) {
  const FloorPlan plan = officePlan();
  LaserSimOptions o;
  o.closed_doors_per_pass = {{"meeting"}};  // the route enters the meeting room
  EXPECT_THROW(simulateLog(plan, o), InvalidArgument);
  o.closed_doors_per_pass = {{"no_such_door"}};
  EXPECT_THROW(simulateLog(plan, o), InvalidArgument);
  o.closed_doors_per_pass = {{}, {"meeting"}};
  o.passes = 1;  // pass 1 never happens
  EXPECT_NO_THROW(simulateLog(plan, o));
  o.passes = 2;
  EXPECT_THROW(simulateLog(plan, o), InvalidArgument);

  FloorPlan through_wall;
  through_wall.walls = room(4, 6);
  through_wall.waypoints = {{1, 1}, {5, 1}};
  EXPECT_THROW(simulateLog(through_wall, LaserSimOptions()), InvalidArgument);

  FloorPlan one_point;
  one_point.walls = room(4, 6);
  one_point.waypoints = {{1, 1}, {1, 1}};
  EXPECT_THROW(simulateLog(one_point, LaserSimOptions()), InvalidArgument);

  for (auto bad : {+[](LaserSimOptions& x) { x.speed = 0; }, +[](LaserSimOptions& x) { x.scan_spacing = -1; },
                   +[](LaserSimOptions& x) { x.passes = 0; }, +[](LaserSimOptions& x) { x.turn_rate = 0; },
                   +[](LaserSimOptions& x) { x.odom_trans_noise = -0.1; }}) {
    LaserSimOptions x;
    bad(x);
    EXPECT_THROW(simulateLog(plan, x), InvalidArgument);
  }
}

TEST(LaserSimLog, RoundTripsThroughACarmenFile) {
  const auto log = simulateLog(officePlan(), LaserSimOptions());
  const std::string path = testing::TempDir() + "/laser_sim_test_office.log";
  laser::writeCarmenLog(path, log);
  const auto back = laser::readCarmenLog(path);
  ASSERT_EQ(back.scans.size(), log.scans.size());
  EXPECT_EQ(back.odom.size(), log.odom.size());
  EXPECT_EQ(back.frontlaser_offset, 0.0);
  for (std::size_t i = 0; i < log.scans.size(); i += 37) {
    EXPECT_NEAR(back.scans[i].pose.x, log.scans[i].pose.x, 1e-5);
    EXPECT_NEAR(back.scans[i].odom.theta, log.scans[i].odom.theta, 1e-5);
    ASSERT_EQ(back.scans[i].scan.size(), log.scans[i].scan.size());
    for (std::size_t k = 0; k < log.scans[i].scan.size(); ++k) {
      ASSERT_NEAR(back.scans[i].scan.ranges[k], log.scans[i].scan.ranges[k], 0.0005 + 1e-9);
    }
  }
}

TEST(LaserSimLog, OfficeSimulatesQuickly) {
  const FloorPlan plan = officePlan();
  const auto t0 = std::chrono::steady_clock::now();
  const auto log = simulateLog(plan, LaserSimOptions());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "[ info     ] simulateLog(office.plan, defaults): " << log.scans.size() << " scans in "
            << seconds * 1e3 << " ms\n";
  EXPECT_LT(seconds, 10.0);  // generous: sanitizer builds run several times slower
}

}  // namespace
}  // namespace selfloc::sim
