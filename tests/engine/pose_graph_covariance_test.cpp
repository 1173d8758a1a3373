#include "engine/mapping/pose_graph_covariance.h"

#include <gtest/gtest.h>

#include "test_maps.h"

#include <Eigen/Dense>

namespace selfloc {
namespace {

TEST(PoseGraphCovariance, ExactMeasurementsRecoverTheTruth) {
  const std::vector<Pose2> truth = testing::squareLoop();
  std::vector<CovarianceEdge> edges;
  for (std::size_t k = 1; k < truth.size(); ++k) edges.push_back({k - 1, k, relativePose(truth[k - 1], truth[k])});
  CovarianceEdge loop{39, 0, relativePose(truth[39], truth[0])};
  loop.loop = true;
  edges.push_back(loop);
  std::vector<Pose2> start;
  for (std::size_t k = 0; k < truth.size(); ++k) start.push_back(truth[k] * Pose2(0.01 * k, 0, 0.003 * k));
  const PoseGraphResult r = optimizePoseGraph(start, edges);
  for (std::size_t k = 0; k < truth.size(); ++k) {
    EXPECT_NEAR(r.poses[k].x, truth[k].x, 1e-6) << k;
    EXPECT_NEAR(r.poses[k].y, truth[k].y, 1e-6) << k;
    EXPECT_NEAR(wrapAngle(r.poses[k].theta - truth[k].theta), 0, 1e-6) << k;
  }
}

// A straight run of 20 steps, one of them along a corridor (its x uncertain), and a loop edge saying
// the run is 0.4 m longer than the steps add up to: the corridor step takes the stretch, the others
// stay as measured. With one sigma for every direction the stretch would be spread over all steps.
TEST(PoseGraphCovariance, AWeakDirectionTakesTheCorrection) {
  const std::size_t n = 21, corridor = 10;
  std::vector<Pose2> poses;
  std::vector<CovarianceEdge> edges;
  for (std::size_t k = 0; k < n; ++k) poses.push_back(Pose2(static_cast<double>(k), 0, 0));
  for (std::size_t k = 1; k < n; ++k) {
    CovarianceEdge e{k - 1, k, Pose2(1, 0, 0)};
    e.covariance = Eigen::Vector3d(0.01 * 0.01, 0.01 * 0.01, 0.002 * 0.002).asDiagonal();
    if (k == corridor) e.covariance(0, 0) = 0.5 * 0.5;
    edges.push_back(e);
  }
  CovarianceEdge loop{0, n - 1, Pose2(20.4, 0, 0)};
  loop.covariance = Eigen::Vector3d(0.01 * 0.01, 0.01 * 0.01, 0.002 * 0.002).asDiagonal();
  edges.push_back(loop);
  PoseGraphOptions o;
  o.loop_loss_scale = 1e6;
  const PoseGraphResult r = optimizePoseGraph(poses, edges, o);
  EXPECT_NEAR(r.poses[n - 1].x, 20.4, 0.02);
  EXPECT_NEAR(r.poses[corridor].x - r.poses[corridor - 1].x, 1.4, 0.02);
  for (std::size_t k = 1; k < n; ++k)
    if (k != corridor) {
      EXPECT_NEAR(r.poses[k].x - r.poses[k - 1].x, 1.0, 0.01) << k;
    }
}

// The covariance of a registration in a corridor along x: x only as certain as the cap allows, y and
// the heading as the Hessian says (plus the floor).
TEST(PoseGraphCovariance, RegistrationCovarianceCapsWhatTheHessianLeavesOpen) {
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  H(1, 1) = 100, H(2, 2) = 400;  // returns on two walls along x: y and theta fixed, x not
  const Eigen::Matrix3d c = registrationCovariance(H, Pose2(), 0.1, 0.01, 0.002, 0.3, 0.05);
  EXPECT_NEAR(std::sqrt(c(0, 0)), std::hypot(0.3, 0.01), 1e-9);
  EXPECT_NEAR(c(1, 1), 0.01 / 100 + 0.01 * 0.01, 1e-9);
  EXPECT_NEAR(c(2, 2), 0.01 / 400 + 0.002 * 0.002, 1e-9);
  // Away from the origin a heading error moves the measured position: the covariance is that of
  // T_from_to's (x, y, theta), not of the perturbation.
  const Eigen::Matrix3d d = registrationCovariance(H, Pose2(0, 2, 0), 0.1, 0.01, 0.002, 0.3, 0.05);
  EXPECT_GT(d(0, 0), c(0, 0));
  EXPECT_THROW(registrationCovariance(H, Pose2(), 0.1, 0.3, 0.002, 0.01, 0.05), InvalidArgument);
}

TEST(PoseGraphCovariance, BadEdgesAreAnError) {
  const std::vector<Pose2> p(3);
  EXPECT_THROW(optimizePoseGraph(p, std::vector<CovarianceEdge>{{0, 5, Pose2()}}), InvalidArgument);
  CovarianceEdge e{0, 1, Pose2()};
  e.covariance = Eigen::Matrix3d::Zero();
  EXPECT_THROW(optimizePoseGraph(p, std::vector<CovarianceEdge>{e}), InvalidArgument);
}

}  // namespace
}  // namespace selfloc
