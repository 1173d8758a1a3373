#include "engine/mapping/pose_graph.h"

#include <gtest/gtest.h>

#include "test_maps.h"

#include <random>

namespace selfloc {
namespace {

constexpr double kPi = std::numbers::pi;

// A square loop of 40 poses: exact relative measurements recover the poses exactly from a drifted start.
TEST(PoseGraph, ExactMeasurementsRecoverTheTruth) {
  const std::vector<Pose2> truth = testing::squareLoop();
  std::vector<PoseEdge> edges;
  for (std::size_t k = 1; k < truth.size(); ++k) edges.push_back({k - 1, k, relativePose(truth[k - 1], truth[k])});
  edges.push_back({39, 0, relativePose(truth[39], truth[0]), 0.1, 0.03, true});
  std::vector<Pose2> start;
  for (std::size_t k = 0; k < truth.size(); ++k) start.push_back(truth[k] * Pose2(0.01 * k, 0, 0.003 * k));
  const PoseGraphResult r = optimizePoseGraph(start, edges);
  for (std::size_t k = 0; k < truth.size(); ++k) {
    EXPECT_NEAR(r.poses[k].x, truth[k].x, 1e-6) << k;
    EXPECT_NEAR(r.poses[k].y, truth[k].y, 1e-6) << k;
    EXPECT_NEAR(wrapAngle(r.poses[k].theta - truth[k].theta), 0, 1e-6) << k;
  }
  EXPECT_LT(r.final_cost, 1e-10);
}

// Drifting odometry and a correct loop edge: without a robust loss the loop closes the gap (with
// one, a correction this large counts as an outlier: why integration's first pass is plain); a wrong
// loop under the robust loss moves the trajectory less than it would without it.
TEST(PoseGraph, LoopEdgeCorrectsDriftAndRobustLossResistsAWrongOne) {
  std::vector<Pose2> truth;
  for (int k = 0; k < 30; ++k) truth.push_back(Pose2(0, 0, 2 * kPi * k / 30) * Pose2(3, 0, kPi / 2));
  std::vector<PoseEdge> odo;
  std::vector<Pose2> dead{truth[0]};
  for (std::size_t k = 1; k < truth.size(); ++k) {
    const Pose2 m = relativePose(truth[k - 1], truth[k]) * Pose2(0, 0, 0.01);  // heading drift
    odo.push_back({k - 1, k, m});
    dead.push_back(dead.back() * m);
  }
  auto ateOf = [&](const std::vector<Pose2>& p) {
    double s = 0;
    for (std::size_t k = 0; k < p.size(); ++k) s += (p[k].translation() - truth[k].translation()).squaredNorm();
    return std::sqrt(s / p.size());
  };
  std::vector<PoseEdge> with_loop = odo;
  with_loop.push_back({29, 0, relativePose(truth[29], truth[0]), 0.05, 0.01, true});
  const double before = ateOf(dead);
  PoseGraphOptions no_robust;
  no_robust.loop_loss_scale = 1e6;
  const double after = ateOf(optimizePoseGraph(dead, with_loop, no_robust).poses);
  EXPECT_LT(after, 0.3 * before);

  EXPECT_LT(ateOf(optimizePoseGraph(dead, with_loop).poses), before);

  std::vector<PoseEdge> wrong = odo;
  wrong.push_back({29, 0, Pose2(2.0, -1.0, 0.5), 0.05, 0.01, true});
  const double moved_robust = ateOf(optimizePoseGraph(dead, wrong).poses);
  const double moved_plain = ateOf(optimizePoseGraph(dead, wrong, no_robust).poses);
  EXPECT_LT(moved_robust, moved_plain);
}

TEST(PoseGraph, BadEdgeIsAnError) {
  const std::vector<Pose2> p(3);
  EXPECT_THROW(optimizePoseGraph(p, {{0, 5, Pose2()}}), InvalidArgument);
}

}  // namespace
}  // namespace selfloc
