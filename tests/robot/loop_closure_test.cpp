#include "engine/mapping/loop_closure.h"

#include <gtest/gtest.h>

#include <vector>

namespace selfloc {
namespace {

// A straight run of `n` 1 m steps, as integrated with step `aliased` placed where the scan before
// it was (a corridor alias), and a loop from the first pose to the last one measuring the truth.
struct Chain {
  std::vector<CovarianceEdge> sequential;
  std::vector<CovarianceEdge> loops;
  std::vector<Pose2> poses;
  std::vector<std::vector<StepAlternative>> alternatives;
};

Chain aliasedRun(std::size_t n, std::size_t aliased) {
  Chain r;
  r.poses.assign(n, Pose2());
  r.alternatives.assign(n, {});
  for (std::size_t k = 1; k < n; ++k) {
    CovarianceEdge e;
    e.from = k - 1, e.to = k;
    e.T_from_to = k == aliased ? Pose2() : Pose2(1, 0, 0);
    r.sequential.push_back(e);
    r.poses[k] = r.poses[k - 1] * e.T_from_to;
  }
  CovarianceEdge loop;
  loop.from = 0, loop.to = n - 1, loop.loop = true;
  loop.T_from_to = Pose2(static_cast<double>(n - 1), 0, 0);
  r.loops.push_back(loop);
  return r;
}

TEST(TakeAlternatives, MovesTheAliasedStepTheLoopContradicts) {
  Chain r = aliasedRun(10, 5);
  r.alternatives[5] = {{Pose2(1, 0, 0), 0.08}, {Pose2(-1, 0, 0), 0.1}};
  LoopClosureOptions o;
  ASSERT_EQ(takeAlternatives(r.alternatives, o, r.sequential, r.loops, r.poses, 1), 1u);
  EXPECT_NEAR(r.sequential[4].T_from_to.x, 1.0, 1e-12);
  EXPECT_NEAR(r.poses[9].x, 9.0, 1e-3);
  EXPECT_NEAR(r.poses[5].x, 5.0, 1e-3);
}

TEST(TakeAlternatives, OfStepsTheGraphCannotTellApartMovesTheEarliestOnly) {
  Chain r = aliasedRun(10, 4);
  // Steps after the alias offer the same displacement: the graph costs them all alike.
  for (std::size_t k = 4; k <= 7; ++k) r.alternatives[k] = {{r.sequential[k - 1].T_from_to * Pose2(1, 0, 0), 0.05}};
  LoopClosureOptions o;
  ASSERT_EQ(takeAlternatives(r.alternatives, o, r.sequential, r.loops, r.poses, 1), 1u);
  EXPECT_NEAR(r.sequential[3].T_from_to.x, 1.0, 1e-12);
  EXPECT_NEAR(r.poses[4].x, 4.0, 1e-3);
  EXPECT_NEAR(r.poses[9].x, 9.0, 1e-3);
}

TEST(TakeAlternatives, KeepsStepsTheLoopsAgreeWith) {
  Chain r = aliasedRun(10, 0);  // no alias: every step 1 m, the loop agrees
  r.alternatives[5] = {{Pose2(), 0.02}, {Pose2(2, 0, 0), 0.03}};
  const std::vector<CovarianceEdge> before = r.sequential;
  const std::vector<Pose2> poses = r.poses;
  LoopClosureOptions o;
  EXPECT_EQ(takeAlternatives(r.alternatives, o, r.sequential, r.loops, r.poses, 1), 0u);
  EXPECT_NEAR(r.sequential[4].T_from_to.x, 1.0, 1e-12);
  EXPECT_NEAR(r.poses[9].x, poses[9].x, 1e-12);
  // Without loops, or switched off, nothing moves.
  Chain a = aliasedRun(10, 5);
  a.alternatives[5] = {{Pose2(1, 0, 0), 0.08}};
  const std::vector<CovarianceEdge> none;
  EXPECT_EQ(takeAlternatives(a.alternatives, o, a.sequential, none, a.poses, 1), 0u);
  o.alternative_cost_ratio = 0;
  EXPECT_EQ(takeAlternatives(a.alternatives, o, a.sequential, a.loops, a.poses, 1), 0u);
  EXPECT_NEAR(a.sequential[4].T_from_to.x, 0.0, 1e-12);
}

TEST(TakeAlternatives, SameAnswerAtEveryThreadCount) {
  std::vector<Pose2> first;
  for (int threads : {1, 2}) {
    Chain r = aliasedRun(12, 6);
    r.alternatives[6] = {{Pose2(1, 0, 0), 0.08}};
    r.alternatives[8] = {{Pose2(2, 0, 0), 0.05}};
    ASSERT_EQ(takeAlternatives(r.alternatives, LoopClosureOptions{}, r.sequential, r.loops, r.poses, threads), 1u);
    if (first.empty()) first = r.poses;
    for (std::size_t k = 0; k < first.size(); ++k) {
      EXPECT_EQ(r.poses[k].x, first[k].x);
      EXPECT_EQ(r.poses[k].y, first[k].y);
      EXPECT_EQ(r.poses[k].theta, first[k].theta);
    }
  }
}

// Marginal loops (LoopClosureOptions::marginal_min_point_inliers): between the confident bounds and
// the marginal ones, a loop joins the graph only once an earlier round closed the estimate and only
// where that estimate predicts it.
TEST(LoopClosureEvidence, MarginalLoopsNeedTheClosedEstimatesAgreement) {
  const LoopClosureOptions o;
  EXPECT_EQ(judgeLoopEvidence(0.6, 0.02, o), LoopEvidence::confident);
  EXPECT_EQ(judgeLoopEvidence(0.48, 0.16, o), LoopEvidence::marginal);  // orebro's closing loop
  EXPECT_EQ(judgeLoopEvidence(0.6, 0.12, o), LoopEvidence::marginal);
  EXPECT_EQ(judgeLoopEvidence(0.35, 0.02, o), LoopEvidence::rejected);
  EXPECT_EQ(judgeLoopEvidence(0.9, 0.25, o), LoopEvidence::rejected);
  PoseError near, far, turned;
  near.trans = 0.1, near.rot = degToRad(1.0);
  far.trans = 0.5, far.rot = 0.0;
  turned.trans = 0.0, turned.rot = degToRad(5.0);
  EXPECT_TRUE(admitLoop(LoopEvidence::confident, false, far, o));
  EXPECT_TRUE(admitLoop(LoopEvidence::marginal, true, near, o));
  EXPECT_FALSE(admitLoop(LoopEvidence::marginal, false, near, o));  // first round: nothing closed yet
  EXPECT_FALSE(admitLoop(LoopEvidence::marginal, true, far, o));
  EXPECT_FALSE(admitLoop(LoopEvidence::marginal, true, turned, o));
  EXPECT_FALSE(admitLoop(LoopEvidence::rejected, true, near, o));
  // Marginal bounds equal to the confident ones: no marginal loops.
  LoopClosureOptions strict;
  strict.marginal_min_point_inliers = strict.min_point_inliers;
  strict.marginal_max_free_conflict = strict.max_free_conflict;
  EXPECT_EQ(judgeLoopEvidence(0.48, 0.16, strict), LoopEvidence::rejected);
  EXPECT_EQ(judgeLoopEvidence(0.6, 0.02, strict), LoopEvidence::confident);
}

}  // namespace
}  // namespace selfloc
