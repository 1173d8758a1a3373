#include "engine/points/point_refinement.h"

#include <gtest/gtest.h>

#include <numbers>

#include "engine/matching/matcher.h"
#include "test_maps.h"

namespace selfloc {
namespace {


TEST(PointRefinement, RecoversTheTruthFromAPerturbedStart) {
  const auto room = testing::irregularRoom();
  const Pose2 g1(1.0, 1.0, 0.3), g2(3.0, 3.5, -0.4);
  const PointSet a(testing::castFreeSpace(room, g1), 0.25, 0.4), b(testing::castFreeSpace(room, g2), 0.25, 0.4);
  const Pose2 truth = relativePose(g1, g2);
  const PointRefineResult r = refineOnPoints(a, b, Pose2(0.15, -0.1, 0.05) * truth);
  ASSERT_TRUE(r.ok);
  const PoseError e = poseError(truth, r.T_1_2);
  // Points sample the walls at different places in the two scans: the lines through neighbours are
  // exact for straight walls, so only corners leave a small residual.
  EXPECT_LT(e.trans, 0.005);
  EXPECT_LT(e.rot, degToRad(0.1));
  // As many points agree as at the truth (scan 2 sees parts of the room scan 1 does not).
  EXPECT_GE(pointInliers(a, b, r.T_1_2, 0.05) + 2, pointInliers(a, b, truth, 0.05));
  EXPECT_GT(pointInliers(a, b, truth, 0.05), b.size() / 2);
  EXPECT_LT(pointInliers(a, b, Pose2(0.3, 0, 0) * truth, 0.05), pointInliers(a, b, r.T_1_2, 0.05));
}

// A bare corridor says nothing about the position along it: the refinement fixes the side and the
// heading and leaves x where it started (the far, sparse samples matched point to point move it by
// no more than their spacing), never to the truth 0.3 m away.
TEST(PointRefinement, BareCorridorLeavesThePositionAlongIt) {
  const std::vector<Segment> corridor = {{{-20, 0}, {20, 0}}, {{20, 2}, {-20, 2}}};
  const PointSet a(testing::castFreeSpace(corridor, Pose2(0, 1, 0)), 0.25, 0.4);
  const PointSet b(testing::castFreeSpace(corridor, Pose2(1, 1, 0)), 0.25, 0.4);
  const Pose2 start(0.7, 0.05, 0.02);
  const PointRefineResult r = refineOnPoints(a, b, start);
  if (r.ok) {
    EXPECT_NEAR(r.T_1_2.x, start.x, 0.05);
    EXPECT_NEAR(r.T_1_2.y, 0.0, 0.005);
    EXPECT_NEAR(r.T_1_2.theta, 0.0, degToRad(0.1));
  } else {
    EXPECT_EQ(r.T_1_2.x, start.x);
  }
}

// The same corridor with a few posts in it: their returns have no line through them, and they pull
// the position along the walls towards the truth (the bare corridor above leaves it at the start).
TEST(PointRefinement, IsolatedPointsPullTheCorridorPositionToTheTruth) {
  std::vector<Segment> scene = {{{-20, 0}, {20, 0}}, {{20, 2}, {-20, 2}}};
  for (double x : {1.5, 2.3, 3.3, 4.6}) scene.push_back({{x + 0.02, 0.4}, {x - 0.02, 0.4}});
  const PointSet a(testing::castFreeSpace(scene, Pose2(0, 1, 0)), 0.25, 0.4);
  const PointSet b(testing::castFreeSpace(scene, Pose2(1, 1, 0)), 0.25, 0.4);
  std::size_t posts = 0;
  for (std::size_t k = 0; k < b.size(); ++k) posts += b.normal(k).isZero() && b.points()[k].y() > -0.61 && b.points()[k].y() < -0.59;
  EXPECT_GE(posts, 3u);  // the posts' returns, 0.6 m right of the robot
  const Pose2 truth(1, 0, 0), start(0.85, 0.05, 0.01);
  const PointRefineResult r = refineOnPoints(a, b, start);
  ASSERT_TRUE(r.ok);
  EXPECT_LT(poseError(truth, r.T_1_2).trans, 0.5 * poseError(truth, start).trans);
  EXPECT_LT(poseError(truth, r.T_1_2).rot, degToRad(0.5));
}

// The same corridor, and scan 2 also sees two table legs 0.3 m before the first two posts that scan
// 1 does not. Least squares pairs the legs with the posts and slides the pose along the walls from
// the truth, losing returns that agreed there (orebro's (210, 211) and (211, 212) in P1); the
// prior-free polish (Huber kernel, gates held until the step stops moving) stays.
TEST(PointRefinement, PriorFreePolishKeepsACorridorPositionThatClutterOfOneScanSlides) {
  std::vector<Segment> scene = {{{-20, 0}, {20, 0}}, {{20, 2}, {-20, 2}}};
  for (double x : {1.5, 2.3, 3.3, 4.6}) scene.push_back({{x + 0.02, 0.4}, {x - 0.02, 0.4}});
  std::vector<Segment> scene2 = scene;
  for (double x : {1.2, 2.0}) scene2.push_back({{x + 0.02, 0.4}, {x - 0.02, 0.4}});
  const MatcherOptions mo;
  const double cell = mo.prior_free_polish.max_distance_start;
  const PointSet a(testing::castFreeSpace(scene, Pose2(0, 1, 0)), 0.25, cell);
  const PointSet b(testing::castFreeSpace(scene2, Pose2(1, 1, 0)), 0.25, cell);
  const Pose2 truth(1, 0, 0);
  const std::size_t at_truth = pointInliers(a, b, truth, 0.05);

  const PointRefineResult least_squares = refineOnPoints(a, b, truth);
  ASSERT_TRUE(least_squares.ok);
  EXPECT_GT(poseError(truth, least_squares.T_1_2).trans, 0.15);
  EXPECT_LT(pointInliers(a, b, least_squares.T_1_2, 0.05), at_truth);

  const PointRefineResult r = refineOnPoints(a, b, truth, mo.prior_free_polish);
  ASSERT_TRUE(r.ok);
  EXPECT_LT(poseError(truth, r.T_1_2).trans, 0.03);
  EXPECT_LT(poseError(truth, r.T_1_2).rot, degToRad(0.5));
  EXPECT_GE(pointInliers(a, b, r.T_1_2, 0.05), at_truth);
}

TEST(PointRefinement, RejectsBadStageAndKernelOptions) {
  PointRefineOptions o;
  o.huber_scale = -0.1;
  EXPECT_THROW(o.validate(), InvalidArgument);
  o = {};
  o.max_distance_mid = -0.3;
  EXPECT_THROW(o.validate(), InvalidArgument);
  o.max_distance_mid = o.max_distance_start + 0.1;
  EXPECT_THROW(o.validate(), InvalidArgument);
}

// Two scans 0.4 m apart along a wall: at the truth every return of the second lies on the wall the
// first saw, but only those that fall within the distance of one of its returns agree by points
// (the first's returns lie up to 0.2 m apart there, several times the distance).
TEST(SurfaceInliers, CountReturnsOnTheLineNotJustNearAReturn) {
  const std::vector<Segment> wall = {{{0.5, -1}, {5, -1}}};
  const PointSet a(testing::castFreeSpace(wall, Pose2(0, 0, 0)), 0.25, 0.4);
  const PointSet b(testing::castFreeSpace(wall, Pose2(0.4, 0, 0)), 0.25, 0.4);
  const Pose2 truth(0.4, 0, 0);
  EXPECT_EQ(surfaceInliers(a, b, truth, 0.3, 0.03), b.size());
  EXPECT_LT(pointInliers(a, b, truth, 0.03), b.size() - 5);
  // Off the wall by more than the distance, nothing agrees.
  EXPECT_EQ(surfaceInliers(a, b, Pose2(0, 0.05, 0) * truth, 0.3, 0.03), 0u);
}

// A thin wall seen from both sides: its two faces coincide, but a return of one scan does not
// confirm the other's (the doors of two rooms back to back, the two sides of a partition).
TEST(SurfaceInliers, AWallSeenFromItsOtherSideDoesNotAgree) {
  const std::vector<Segment> wall = {{{-0.8, 0}, {0.8, 0}}};
  const Pose2 below(0, -1, std::numbers::pi / 2), above(0, 1, -std::numbers::pi / 2),
      also_below(0.3, -1.2, std::numbers::pi / 2 + 0.1);
  const PointSet a(testing::castFreeSpace(wall, below), 0.25, 0.4);
  const PointSet b(testing::castFreeSpace(wall, above), 0.25, 0.4);
  const PointSet c(testing::castFreeSpace(wall, also_below), 0.25, 0.4);
  ASSERT_GT(b.size(), 100u);
  EXPECT_EQ(pointInliers(a, b, relativePose(below, above), 0.1), b.size());
  EXPECT_EQ(surfaceInliers(a, b, relativePose(below, above), 0.3, 0.1), 0u);
  EXPECT_EQ(surfaceInliers(a, c, relativePose(below, also_below), 0.3, 0.1), c.size());
}

TEST(PointRefinement, TooFewPointsKeepTheStart) {
  const PointSet empty(FreeSpace{}, 0.25, 0.4);
  const PointRefineResult r = refineOnPoints(empty, empty, Pose2(1, 2, 3));
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.T_1_2.y, 2);
}

}  // namespace
}  // namespace selfloc
