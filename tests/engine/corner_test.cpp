#include "engine/matching/corner.h"

#include <gtest/gtest.h>

#include "engine/matching/candidates.h"
#include "test_maps.h"

namespace selfloc {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(Corner, SegmentsMeetingAtAVertex) {
  const std::vector<Segment> s = {{{0, 0}, {2, 0}}, {{2, 0}, {2, 1}}};
  const auto c = makeCorner(s, 0, 1, {});
  ASSERT_TRUE(c);
  EXPECT_TRUE(c->vertex.isApprox(Vec2(2, 0), 1e-12));
  EXPECT_NEAR(c->amplitude, kPi / 2, 1e-12);
  // Directed segments: side a runs along +x, side b along +y, a quarter turn counter-clockwise.
  EXPECT_NEAR(wrapAngle(c->dir_b - c->dir_a), c->amplitude, 1e-12);
  EXPECT_NEAR(c->dir_a, 0, 1e-12);
  EXPECT_NEAR(c->dir_b, kPi / 2, 1e-12);
  EXPECT_EQ(c->seg_a, 0);
}

TEST(Corner, ExtensionsMeetingWithinTolerance) {
  const std::vector<Segment> s = {{{0, 0}, {1.8, 0}}, {{2, 0.2}, {2, 1}}};
  const auto c = makeCorner(s, 0, 1, {});
  ASSERT_TRUE(c);
  EXPECT_TRUE(c->vertex.isApprox(Vec2(2, 0), 1e-12));
  CornerOptions tight;
  tight.vertex_tolerance = 0.1;
  EXPECT_FALSE(makeCorner(s, 0, 1, tight));
}

TEST(Corner, FarCrossingIsNoCorner) {
  const std::vector<Segment> s = {{{0, 0}, {1, 0}}, {{3, 1}, {3, 2}}};  // lines cross 2 m / 1 m away
  CornerOptions o;
  o.vertex_tolerance = 1.5;
  EXPECT_FALSE(makeCorner(s, 0, 1, o));
  o.vertex_tolerance = 2.5;
  EXPECT_TRUE(makeCorner(s, 0, 1, o));
}

TEST(Corner, AmplitudeIsTheCounterClockwiseTurnOfDirectedSides) {
  // The same two lines with one side reversed: the turn from a to b becomes its supplement.
  const std::vector<Segment> s = {{{0, 0}, {2, 0}}, {{2, 0}, {3, 1}}, {{3, 1}, {2, 0}}};
  const auto c1 = makeCorner(s, 0, 1, {});
  const auto c2 = makeCorner(s, 0, 2, {});
  ASSERT_TRUE(c1 && c2);
  EXPECT_NEAR(c1->amplitude, kPi / 4, 1e-12);
  EXPECT_NEAR(c2->amplitude, 3 * kPi / 4, 1e-12);
}

TEST(Corner, ParallelAndShallowAnglesAreRejected) {
  const std::vector<Segment> s = {{{0, 0}, {1, 0}}, {{1, 0}, {2, 0.05}}, {{0, 1}, {1, 1}}};
  EXPECT_FALSE(makeCorner(s, 0, 1, {}));
  EXPECT_FALSE(makeCorner(s, 0, 2, {}));
}

TEST(Corner, SideOrderDoesNotDependOnSegmentOrder) {
  const std::vector<Segment> s = {{{0, 0}, {2, 0}}, {{2, 0}, {2, 1}}};
  const auto c1 = makeCorner(s, 0, 1, {});
  const std::vector<Segment> r = {s[1], s[0]};
  const auto c2 = makeCorner(r, 0, 1, {});
  ASSERT_TRUE(c1 && c2);
  EXPECT_NEAR(c1->dir_a, c2->dir_a, 1e-12);
  EXPECT_NEAR(c1->dir_b, c2->dir_b, 1e-12);
}

TEST(Corner, TransformBringsCornerOntoItsCounterpartExactly) {
  const auto room = testing::irregularRoom();
  const Pose2 T_1_2(1.3, -0.7, 0.9);
  const auto moved = testing::transformed(room, T_1_2.inverse());
  const auto c1 = allCorners(room, {});
  const auto c2 = allCorners(moved, {});
  ASSERT_EQ(c1.size(), c2.size());
  ASSERT_GT(c1.size(), 8u);
  for (std::size_t k = 0; k < c1.size(); ++k) {
    ASSERT_EQ(c1[k].seg_a, c2[k].seg_a);
    const Pose2 T = cornerTransform(c1[k], c2[k]);
    EXPECT_NEAR(T.x, T_1_2.x, 1e-9);
    EXPECT_NEAR(T.y, T_1_2.y, 1e-9);
    EXPECT_NEAR(wrapAngle(T.theta - T_1_2.theta), 0, 1e-9);
  }
}

TEST(Corner, SuccessiveCornersAreAmongAllCorners) {
  const auto room = testing::irregularRoom();
  const auto all = allCorners(room, {});
  for (const Corner& c : successiveCorners(room, {})) {
    EXPECT_EQ(std::abs(c.seg_a - c.seg_b), 1);
    bool in = false;
    for (const Corner& a : all) in = in || (a.seg_a == c.seg_a && a.seg_b == c.seg_b);
    EXPECT_TRUE(in);
  }
}

}  // namespace
}  // namespace selfloc

namespace selfloc {
namespace {

TEST(Corner, StrongestKeepsTheLongestSidedInOrder) {
  std::vector<Corner> c(5);
  const double strength[] = {0.5, 2.0, 1.0, 3.0, 1.0};
  for (int k = 0; k < 5; ++k) c[k].strength = strength[k], c[k].seg_a = k;
  const auto s = strongestCorners(c, 3);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].seg_a, 1);  // original order kept: 1 (2.0), 2 (1.0, first of the tie), 3 (3.0)
  EXPECT_EQ(s[1].seg_a, 2);
  EXPECT_EQ(s[2].seg_a, 3);
  EXPECT_EQ(strongestCorners(c, 0).size(), 5u);
}

}  // namespace
}  // namespace selfloc
