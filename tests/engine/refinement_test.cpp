#include "engine/refinement.h"

#include <gtest/gtest.h>

#include <vector>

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

TEST(Refinement, RejectsBadEigenRatio) {
  RefineOptions o;
  o.min_eigen_ratio = 1.0;
  EXPECT_THROW(o.validate(), InvalidArgument);
  o.min_eigen_ratio = -0.1;
  EXPECT_THROW(o.validate(), InvalidArgument);
}

}  // namespace
}  // namespace selfloc
