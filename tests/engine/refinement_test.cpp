#include "engine/matching/refinement.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "engine/points/point_refinement.h"

#include "engine/error.h"

namespace selfloc {
namespace {

// A corridor whose upper wall jogs by 10 cm over 2 m: the jog is the only thing that fixes the
// position along the corridor, and only weakly (the lines differ by 3 degrees).
struct JoggedCorridor {
  std::vector<Segment> m1 = {
      {{0, 0}, {12, 0}}, {{12, 2.0}, {6, 2.0}}, {{6, 2.0}, {4, 2.1}}, {{4, 2.1}, {0, 2.1}}};
  Pose2 truth{1.0, 0.0, 0.0};
  std::vector<Segment> m2() const {
    std::vector<Segment> out;
    for (const Segment& s : m1) out.push_back(s.transformed(truth.inverse()));
    return out;
  }
};

TEST(Refinement, TruncatedStepKeepsTheWeaklyFixedPositionAlongACorridor) {
  const JoggedCorridor c;
  const auto m2 = c.m2();
  const SegmentIndex index(c.m1, 0.25);
  EvaluationScratch scratch;
  const Pose2 start = c.truth * Pose2(0.3, 0.05, 0.0);  // 0.3 m along, 5 cm across
  RefineOptions o;
  o.min_eigen_ratio = 0.001;
  const RefineResult r = refineTransform(index, m2, start, o, scratch);
  ASSERT_TRUE(r.ok);
  const Pose2 e = c.truth.inverse() * r.T_1_2;
  EXPECT_NEAR(e.x, 0.3, 0.01);  // along: where the start put it
  EXPECT_NEAR(e.y, 0.0, 0.005);  // across: fixed by the walls
  EXPECT_NEAR(e.theta, 0.0, degToRad(0.05));
}

TEST(Refinement, PlainStepFollowsTheJog) {
  // On exact data the jog is right; on real scans the few degrees of it are mostly fit noise, which
  // is why the matcher truncates without a prior (MatcherOptions::refine_min_eigen_ratio).
  const JoggedCorridor c;
  const auto m2 = c.m2();
  const SegmentIndex index(c.m1, 0.25);
  EvaluationScratch scratch;
  const RefineResult r = refineTransform(index, m2, c.truth * Pose2(0.3, 0.05, 0.0), {}, scratch);
  ASSERT_TRUE(r.ok);
  const Pose2 e = c.truth.inverse() * r.T_1_2;
  EXPECT_NEAR(e.x, 0.0, 1e-3);
  EXPECT_NEAR(e.y, 0.0, 1e-3);
}

TEST(Refinement, TruncatedStepStraightensACandidateBetweenParallelWalls) {
  // Two exactly parallel walls fix the heading and the offset across them, nothing along them: a
  // singular normal matrix. The plain step cannot be taken (the start comes back, ok = false); the
  // truncated one still turns and moves the candidate onto the walls and leaves it where it was along
  // them (a candidate from a segment end, a degree off, was otherwise scored as it came).
  const std::vector<Segment> m1 = {{{0, 0}, {12, 0}}, {{12, 2}, {0, 2}}};
  const Pose2 truth(1.0, 0.0, 0.0);
  std::vector<Segment> m2;
  for (const Segment& s : m1) m2.push_back(s.transformed(truth.inverse()));
  const SegmentIndex index(m1, 0.25);
  EvaluationScratch scratch;
  const Pose2 start = truth * Pose2(0.2, 0.05, degToRad(1.0));
  const RefineResult plain = refineTransform(index, m2, start, {}, scratch);
  EXPECT_FALSE(plain.ok);
  EXPECT_EQ(plain.T_1_2.theta, start.theta);
  RefineOptions o;
  o.min_eigen_ratio = 0.001;
  const RefineResult r = refineTransform(index, m2, start, o, scratch);
  ASSERT_TRUE(r.ok);
  EXPECT_NEAR(r.T_1_2.y, 0.0, 1e-6);                 // across: onto the walls
  EXPECT_NEAR(r.T_1_2.theta, 0.0, 1e-7);             // heading: along them
  EXPECT_NEAR(r.T_1_2.x, start.x, 0.2);              // along: about where it started ...
  EXPECT_GT(std::abs(r.T_1_2.x - truth.x), 0.05);    // ... not at the truth, which nothing fixes
}

TEST(Refinement, TruncatedStepConvergesWhereEverythingIsConstrained) {
  // A room's walls in every direction: truncation drops nothing.
  const std::vector<Segment> room = {{{0, 0}, {6, 0}}, {{6, 0}, {6, 4}}, {{6, 4}, {0, 4}},
                                     {{0, 4}, {0, 0}}, {{2, 1}, {3, 2.5}}};
  const Pose2 truth(0.7, -1.2, 0.4);
  std::vector<Segment> m2;
  for (const Segment& s : room) m2.push_back(s.transformed(truth.inverse()));
  const SegmentIndex index(room, 0.25);
  EvaluationScratch scratch;
  RefineOptions o;
  o.min_eigen_ratio = 0.001;
  const RefineResult r = refineTransform(index, m2, Pose2(0.08, -0.06, 0.03) * truth, o, scratch);
  ASSERT_TRUE(r.ok);
  EXPECT_NEAR(r.T_1_2.x, truth.x, 1e-6);
  EXPECT_NEAR(r.T_1_2.y, truth.y, 1e-6);
  EXPECT_NEAR(wrapAngle(r.T_1_2.theta - truth.theta), 0, 1e-7);
}

// PointSet::nearest visits only the cells the gate reaches; it must answer as a brute-force scan of
// every point does (the nearest within the gate, the lowest index among equals), including points
// on cell boundaries and at exactly the gate.
TEST(PointSetNearest, EqualsBruteForce) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  FreeSpace f;
  f.angle_min = -1.5;
  f.angle_increment = 0.01;
  for (int k = 0; k < 300; ++k) f.range.push_back(static_cast<float>(0.5 + 4.5 * std::abs(u(rng)) / 3));
  const double cell = 0.4;
  const PointSet set(f, 0.25, cell);
  const auto& p = set.points();
  std::vector<Vec2> queries;
  for (int k = 0; k < 3000; ++k) queries.push_back({u(rng) + 2, u(rng)});
  for (int k = 0; k < 200; ++k) queries.push_back(p[k] + Vec2(0.1, 0.0));   // a point exactly at 0.1
  for (int k = 0; k < 200; ++k) queries.push_back(p[k] + Vec2(0.0, -0.4));  // a cell away
  for (double gate : {0.02, 0.05, 0.1, 0.25, 0.4}) {
    for (const Vec2& q : queries) {
      long best = -1;
      double best_d2 = gate * gate;
      for (std::size_t k = 0; k < p.size(); ++k) {
        const double d2 = (p[k] - q).squaredNorm();
        if (d2 < best_d2) best_d2 = d2, best = static_cast<long>(k);
      }
      ASSERT_EQ(set.nearest(q, gate), best) << "gate " << gate << " at " << q.transpose();
    }
  }
}

TEST(Refinement, RejectsBadEigenRatio) {
  RefineOptions o;
  o.min_eigen_ratio = 1.0;
  EXPECT_THROW(o.validate(), InvalidArgument);
  o.min_eigen_ratio = -0.1;
  EXPECT_THROW(o.validate(), InvalidArgument);
}

}  // namespace
}  // namespace selfloc
