#include "engine/matching/evaluation.h"

#include <gtest/gtest.h>

#include <random>

#include "engine/geometry/free_space.h"
#include "engine/matching/refinement.h"
#include "test_maps.h"

namespace selfloc {
namespace {

double totalLength(const std::vector<Segment>& s) {
  double t = 0;
  for (const auto& x : s) t += x.length();
  return t;
}

TEST(Evaluation, TrueTransformMatchesEverySegment) {
  const auto room = testing::irregularRoom();
  const Pose2 T(2.0, 1.0, -2.5);
  const auto m2 = testing::transformed(room, T.inverse());
  const SegmentIndex index(room, 0.15);
  EvaluationScratch scratch;
  EXPECT_NEAR(measureTransform(index, m2, T, {}, scratch), totalLength(room), 1e-9);
  // Half a metre off along x: only walls parallel to x can still match, and not all of them.
  const double off = measureTransform(index, m2, Pose2(0.5, 0, 0) * T, {}, scratch);
  EXPECT_LT(off, 0.6 * totalLength(room));
}

TEST(Evaluation, OverlapAndDistanceTests) {
  const Segment s1{{0, 0}, {2, 0}};
  SegmentMatch m;
  EXPECT_TRUE(matchSegments(s1, {{1, 0.05}, {3, 0.05}}, {}, m));
  EXPECT_NEAR(m.overlap, 1.0, 1e-12);
  EXPECT_NEAR(m.d_lo, 0.05, 1e-12);
  EXPECT_FALSE(matchSegments(s1, {{1, 0.3}, {3, 0.3}}, {}, m));   // too far from the line
  EXPECT_FALSE(matchSegments(s1, {{2.5, 0}, {3, 0}}, {}, m));     // no overlap
  EXPECT_FALSE(matchSegments(s1, {{0, 0}, {2, 0.4}}, {}, m));     // 11 degrees off
  EXPECT_FALSE(matchSegments(s1, {{2, 0.01}, {0, -0.01}}, {}, m)); // seen from the other side
}

// The grid index must find exactly what brute force finds: same measure, bit for bit.
TEST(Evaluation, IndexedMeasureEqualsBruteForce) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  const auto room = testing::irregularRoom();
  for (double cell : {0.25, 1.0, 3.0}) {
    const SegmentIndex index(room, 0.15, cell, /*grid_above=*/0);  // force the grid
    EvaluationScratch scratch;
    for (int k = 0; k < 500; ++k) {
      const Pose2 truth(3 * u(rng), 3 * u(rng), 3 * u(rng));
      const auto m2 = testing::transformed(room, truth.inverse());
      const Pose2 T = Pose2(0.2 * u(rng), 0.2 * u(rng), 0.05 * u(rng)) * truth;
      EXPECT_EQ(measureTransform(index, m2, T, {}, scratch),
                measureTransformBruteForce(room, m2, T, {}));
    }
  }
}

// Returns taken once (sensorReturns) give the conflict count of the FreeSpace overload, which is
// FreeSpace::contains over every stride-th return moved into the other map.
TEST(Evaluation, PointConflictOnReturnsTakenOnceEqualsThePerCallCount) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  const auto room = testing::irregularRoom();
  for (int k = 0; k < 200; ++k) {
    const Pose2 g1(3 + u(rng), 3 + u(rng), 3 * u(rng)), g2(3 + u(rng), 3 + u(rng), 3 * u(rng));
    FreeSpace f1 = testing::castFreeSpace(room, g1), f2 = testing::castFreeSpace(room, g2);
    f2.sensor = Pose2(0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng));  // a laser off the robot's origin
    const Pose2 T = Pose2(0.5 * u(rng), 0.5 * u(rng), 0.2 * u(rng)) * g1.inverse() * g2;
    for (std::size_t stride : {1u, 4u}) {
      std::size_t brute = 0;
      for (std::size_t r = 0; r < f2.range.size(); r += stride) {
        if (!(f2.range[r] > 0)) continue;
        const double a = f2.angle_min + static_cast<double>(r) * f2.angle_increment;
        const Vec2 p(f2.range[r] * std::cos(a), f2.range[r] * std::sin(a));
        brute += f1.contains((T * f2.sensor).apply(p), 0.3);
      }
      const std::size_t per_call = pointConflict(f1, f2, T, 0.3, stride);
      EXPECT_EQ(pointConflict(f1, sensorReturns(f2, stride), T, 0.3), per_call);
      EXPECT_NEAR(static_cast<double>(per_call), static_cast<double>(brute), 1.0);  // rounding at a border
    }
  }
}

TEST(Refinement, ConvergesToTheTruthFromANearbyStart) {
  const auto room = testing::irregularRoom();
  const Pose2 truth(0.7, -1.2, 0.4);
  const auto m2 = testing::transformed(room, truth.inverse());
  const SegmentIndex index(room, 0.25);
  EvaluationScratch scratch;
  const Pose2 start = Pose2(0.08, -0.06, 0.03) * truth;
  const RefineResult r = refineTransform(index, m2, start, {}, scratch);
  ASSERT_TRUE(r.ok);
  EXPECT_NEAR(r.T_1_2.x, truth.x, 1e-6);
  EXPECT_NEAR(r.T_1_2.y, truth.y, 1e-6);
  EXPECT_NEAR(wrapAngle(r.T_1_2.theta - truth.theta), 0, 1e-7);
}

TEST(Refinement, DegenerateCorridorKeepsTheStart) {
  // Two parallel walls fix neither the position along them: the refinement must not invent one.
  const std::vector<Segment> corridor = {{{0, 0}, {10, 0}}, {{0, 2}, {10, 2}}};
  const SegmentIndex index(corridor, 0.25);
  EvaluationScratch scratch;
  const Pose2 start(0.3, 0.05, 0.0);
  const RefineResult r = refineTransform(index, corridor, start, {}, scratch);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.T_1_2.x, start.x);
}

}  // namespace
}  // namespace selfloc
