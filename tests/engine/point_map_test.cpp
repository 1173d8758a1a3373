#include "engine/points/point_map.h"

#include <gtest/gtest.h>

#include <Eigen/LU>

#include "engine/error.h"
#include "test_maps.h"

namespace selfloc {
namespace {


// The returns of a scan taken at `pose`, in the world frame.
ScanPoints worldPoints(const std::vector<Segment>& walls, const Pose2& pose) {
  return scanPoints(testing::castFreeSpace(walls, pose)).transformed(pose);
}

TEST(PointMap, ScanPointsFaceTheirSensor) {
  const ScanPoints s = scanPoints(testing::castFreeSpace(testing::irregularRoom(), Pose2(1, 1, 0.2)));
  ASSERT_GT(s.size(), 300u);
  for (std::size_t k = 0; k < s.size(); ++k) {
    EXPECT_NEAR(s.view[k].norm(), 1.0, 1e-9);
    EXPECT_NEAR(s.view[k].dot(-s.points[k].normalized()), 1.0, 1e-9);  // the sensor is the frame's origin
  }
}

// Two scans make the map; a third, started 0.2 m and 4 degrees off, lands on the truth.
TEST(PointMap, RegistersAScanFromAPerturbedStart) {
  const auto room = testing::irregularRoom();
  const PointMap map({worldPoints(room, Pose2(1, 1, 0.3)), worldPoints(room, Pose2(5, 1, 2.0))});
  const Pose2 truth(3.0, 3.5, -0.4);
  const ScanPoints scan = scanPoints(testing::castFreeSpace(room, truth));
  const PointMatchResult r = matchScanToMap(map, scan, Pose2(0.15, -0.12, degToRad(4)) * truth);
  ASSERT_TRUE(r.ok);
  const PoseError e = poseError(truth, r.T_map_scan);
  EXPECT_LT(e.trans, 0.005);
  EXPECT_LT(e.rot, degToRad(0.1));
  EXPECT_GT(r.inlier_fraction, 0.8);
  EXPECT_EQ(pointMapInliers(map, scan, r.T_map_scan, 0.05), r.inliers);
  EXPECT_LT(pointMapInliers(map, scan, Pose2(0.3, 0, 0) * truth, 0.05), r.inliers);
  // The Hessian is that of a scene that fixes every direction.
  EXPECT_GT(r.hessian.determinant(), 0.0);
}

// A thin wall seen from its two sides: the returns of one side never pair with the other side's.
TEST(PointMap, TheTwoFacesOfAWallAreNotMatched) {
  const std::vector<Segment> wall = {{{0, -3}, {0, 3}}};
  const PointMap map({worldPoints(wall, Pose2(-2, 0, 0))});  // seen from x < 0
  const Vec2 on_wall(0.0, 0.5);
  EXPECT_GE(map.nearest(on_wall, Vec2(-1, 0), 0.2, true), 0);  // facing the same way
  EXPECT_EQ(map.nearest(on_wall, Vec2(1, 0), 0.2, true), -1);  // facing the other way
  EXPECT_EQ(map.nearest(on_wall, Vec2(1, 0), 0.2, false), -1);
}

// A bare corridor leaves the position along it open: the returns fix the side and the heading and
// keep x where it started; a prior decides x.
TEST(PointMap, BareCorridorTakesThePositionAlongItFromThePrior) {
  const std::vector<Segment> corridor = {{{-30, 0}, {30, 0}}, {{30, 2}, {-30, 2}}};
  const PointMap map({worldPoints(corridor, Pose2(0, 1, 0))});
  const Pose2 truth(0.5, 1.0, 0.0);
  const ScanPoints scan = scanPoints(testing::castFreeSpace(corridor, truth));
  const Pose2 start(0.8, 1.1, degToRad(2));
  const PointMatchResult free = matchScanToMap(map, scan, start);
  ASSERT_TRUE(free.ok);
  EXPECT_NEAR(free.T_map_scan.y, 1.0, 0.005);
  EXPECT_NEAR(free.T_map_scan.theta, 0.0, degToRad(0.1));
  EXPECT_NEAR(free.T_map_scan.x, 0.8, 0.02);
  const PointMatchResult held = matchScanToMap(map, scan, start, {}, PosePrior{Pose2(0.55, 1.3, 0.1), 0.1, 0.1});
  ASSERT_TRUE(held.ok);
  EXPECT_NEAR(held.T_map_scan.x, 0.55, 0.01);  // x from the prior ...
  EXPECT_NEAR(held.T_map_scan.y, 1.0, 0.005);  // ... the rest from the returns
  EXPECT_NEAR(held.T_map_scan.theta, 0.0, degToRad(0.1));
  // The Hessian says so: nothing along x.
  EXPECT_LT(free.hessian(0, 0), 1e-6 * free.hessian(1, 1));
}

// The information of the agreeing returns: a bare corridor leaves x open (an eigenvalue of about
// zero along it, the walls' returns in the other two); a pillar in it (a small square, too small for
// lines of its own at range) fixes x through its returns point to point, which the point-to-line
// Hessian does not count.
TEST(PointMap, InformationSeesTheDirectionACorridorLeavesOpenAndAPillarFixes) {
  const std::vector<Segment> corridor = {{{-30, 0}, {30, 0}}, {{30, 3}, {-30, 3}}};
  const Pose2 truth(0.5, 1.5, 0.0);
  {
    const PointMap map({worldPoints(corridor, Pose2(0, 1.5, 0))});
    const ScanPoints scan = scanPoints(testing::castFreeSpace(corridor, truth));
    const Eigen::Matrix3d H = pointMapInformation(map, scan, truth, 0.05);
    EXPECT_EQ(H, H.transpose());
    EXPECT_LT(H(0, 0), 1e-6 * H(1, 1));
    EXPECT_GT(H(1, 1), 100.0);  // every return on a wall counts once along its normal (y)
  }
  std::vector<Segment> with_pillar = corridor;
  const double c = 0.04;  // a 8 cm post at x = 4, y = 1.5
  with_pillar.push_back({{4 - c, 1.5 - c}, {4 - c, 1.5 + c}});
  with_pillar.push_back({{4 - c, 1.5 + c}, {4 + c, 1.5 + c}});
  with_pillar.push_back({{4 + c, 1.5 + c}, {4 + c, 1.5 - c}});
  with_pillar.push_back({{4 + c, 1.5 - c}, {4 - c, 1.5 - c}});
  const PointMap map({worldPoints(with_pillar, Pose2(0, 1.5, 0))});
  const ScanPoints scan = scanPoints(testing::castFreeSpace(with_pillar, truth));
  const Eigen::Matrix3d H = pointMapInformation(map, scan, truth, 0.05);
  EXPECT_GE(H(0, 0), 1.0);  // at least one return of the post agrees point to point
  const PointMatchResult r = matchScanToMap(map, scan, truth);
  EXPECT_LT(r.hessian(0, 0), 1e-6 * r.hessian(1, 1));  // the lines alone leave x open
}

TEST(PointMap, TooFewPointsIsNotOk) {
  const PointMap empty(std::vector<ScanPoints>{});
  const ScanPoints scan = scanPoints(testing::castFreeSpace(testing::irregularRoom(), Pose2(1, 1, 0)));
  const PointMatchResult r = matchScanToMap(empty, scan, Pose2(0.1, 0, 0));
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.T_map_scan.x, 0.1);
}

TEST(PointMap, BadOptionsAreAnError) {
  PointMapOptions m;
  m.voxel = 0;
  EXPECT_THROW(m.validate(), InvalidArgument);
  PointMatchOptions o;
  o.point_sigma = -1;
  EXPECT_THROW(o.validate(), InvalidArgument);
}

// The window search finds a scan 2.5 m and 70 degrees from the map's first scan with no prior at all,
// and the refinement from its best candidate lands on the truth.
TEST(PoseSearch, FindsAFarMotionWithoutAPrior) {
  const auto room = testing::irregularRoom();
  const Pose2 map_pose(2, 2, 0.3), other(5, 3, 2.5);
  // In the frame of the first scan: two 180-degree scans that see most of the room.
  const PointMap map({scanPoints(testing::castFreeSpace(room, map_pose)),
                      scanPoints(testing::castFreeSpace(room, other)).transformed(map_pose.inverse() * other)});
  const Pose2 truth = map_pose.inverse() * Pose2(4.0, 3.5, 0.3 + degToRad(70));
  const ScanPoints scan = scanPoints(testing::castFreeSpace(room, map_pose * truth));
  const std::vector<PoseCandidate> c = searchScanOnMap(map, scan, Pose2());
  ASSERT_FALSE(c.empty());
  EXPECT_LE(c.size(), PoseSearchOptions{}.candidates);
  for (std::size_t k = 1; k < c.size(); ++k) EXPECT_LE(c[k].score, c[k - 1].score);
  const PoseError coarse = poseError(truth, c[0].T_map_scan);
  EXPECT_LT(coarse.trans, 0.15);
  EXPECT_LT(coarse.rot, degToRad(2.5));
  const PointMatchResult r = matchScanToMap(map, scan, c[0].T_map_scan);
  ASSERT_TRUE(r.ok);
  EXPECT_LT(poseError(truth, r.T_map_scan).trans, 0.01);
  EXPECT_LT(poseError(truth, r.T_map_scan).rot, degToRad(0.2));
  // A window that does not hold the truth does not find it.
  PoseSearchOptions narrow;
  narrow.window_translation = 0.5;
  narrow.window_rotation = degToRad(20);
  for (const PoseCandidate& p : searchScanOnMap(map, scan, Pose2(), narrow)) {
    EXPECT_LE(std::abs(p.T_map_scan.theta), degToRad(20) + 1e-9);
    EXPECT_LE(std::max(std::abs(p.T_map_scan.x), std::abs(p.T_map_scan.y)), 0.5 + 1e-9);
    EXPECT_GT(poseError(truth, p.T_map_scan).trans, 0.5);
  }
}

TEST(PoseSearch, EmptyInputsAndBadOptions) {
  const auto room = testing::irregularRoom();
  const ScanPoints scan = scanPoints(testing::castFreeSpace(room, Pose2(2, 2, 0)));
  const PointMap map({scan});
  EXPECT_TRUE(searchScanOnMap(map, ScanPoints{}, Pose2()).empty());
  EXPECT_TRUE(searchScanOnMap(PointMap({}), scan, Pose2()).empty());
  PoseSearchOptions o;
  o.resolution = 0;
  EXPECT_THROW(searchScanOnMap(map, scan, Pose2(), o), InvalidArgument);
  o = {};
  o.window_rotation = 4;
  EXPECT_THROW(searchScanOnMap(map, scan, Pose2(), o), InvalidArgument);
  o = {};
  o.candidates = 0;
  EXPECT_THROW(searchScanOnMap(map, scan, Pose2(), o), InvalidArgument);
  o = {};
  o.max_cells = 100;  // the room needs thousands of 10 cm cells
  EXPECT_THROW(searchScanOnMap(map, scan, Pose2(), o), InvalidArgument);
}

}  // namespace
}  // namespace selfloc
