// The pose EKF (engine/localization/pose_ekf.h): prediction against pose composition and numerical
// Jacobians, the bearing/range model against finite differences, the update against the information
// form, the chi-square gates against tabulated quantiles, and convergence on bearings to known points.
#include "engine/localization/pose_ekf.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "engine/error.h"

namespace selfloc {
namespace {

Eigen::Vector3d vec(const Pose2& p) { return {p.x, p.y, p.theta}; }

TEST(PoseEkfPredict, MeanIsCompositionAndCovarianceMatchesNumericalJacobians) {
  PoseEkfState s;
  s.mean = {1.0, -2.0, 0.7};
  s.cov << 0.04, 0.01, 0.002, 0.01, 0.09, -0.003, 0.002, -0.003, 0.01;
  const Pose2 u(0.3, 0.05, 0.2);
  Eigen::Matrix3d Q = Eigen::Vector3d(1e-4, 4e-4, 9e-4).asDiagonal();
  const PoseEkfState p = predictPose(s, u, Q);
  const Pose2 expect = s.pose() * u;
  EXPECT_NEAR(p.mean.x(), expect.x, 1e-15);
  EXPECT_NEAR(p.mean.y(), expect.y, 1e-15);
  EXPECT_NEAR(p.mean.z(), expect.theta, 1e-15);
  // Central differences of (pose, increment) -> pose * increment.
  Eigen::Matrix3d F, G;
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d dx = Eigen::Vector3d::Zero();
    dx(k) = h;
    auto compose = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
      return vec(Pose2(a.x(), a.y(), a.z()) * Pose2(b.x(), b.y(), b.z()));
    };
    F.col(k) = (compose(s.mean + dx, vec(u)) - compose(s.mean - dx, vec(u))) / (2 * h);
    G.col(k) = (compose(s.mean, vec(u) + dx) - compose(s.mean, vec(u) - dx)) / (2 * h);
  }
  const Eigen::Matrix3d expect_cov = F * s.cov * F.transpose() + G * Q * G.transpose();
  EXPECT_LT((p.cov - expect_cov).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(PoseEkfObserve, BearingAndRangeJacobiansMatchFiniteDifferences) {
  const Eigen::Vector3d x(0.4, 0.3, -2.9);
  const Vec2 L(-1.5, 2.0);
  const auto m = observePoint(x, L);
  EXPECT_NEAR(m.range_m, std::hypot(-1.9, 1.7), 1e-15);
  EXPECT_NEAR(m.bearing_rad, wrapAngle(std::atan2(1.7, -1.9) + 2.9), 1e-15);
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d dx = Eigen::Vector3d::Zero();
    dx(k) = h;
    const auto a = observePoint(x + dx, L), b = observePoint(x - dx, L);
    EXPECT_NEAR(m.H_bearing(k), wrapAngle(a.bearing_rad - b.bearing_rad) / (2 * h), 1e-7);
    EXPECT_NEAR(m.H_range(k), (a.range_m - b.range_m) / (2 * h), 1e-7);
  }
}

TEST(PoseEkfUpdate, AgreesWithTheInformationForm) {
  PoseEkfState s;
  s.mean = {2.0, 1.0, 0.1};
  s.cov << 0.02, 0.004, 0.001, 0.004, 0.03, 0.002, 0.001, 0.002, 0.005;
  PointMeasurement z;
  z.bearing_rad = 0.6;
  z.bearing_sigma_rad = 0.01;
  z.range_m = 2.2;
  z.range_sigma_m = 0.05;
  const Vec2 L(3.5, 2.6);
  const PointInnovation in = pointInnovation(s, L, z);
  ASSERT_EQ(in.dof(), 2);
  const PoseEkfState u = applyInnovation(s, in);
  // Information form: P+ = (P^-1 + H^T R^-1 H)^-1, x+ = x + P+ H^T R^-1 nu.
  Eigen::Matrix2d R = Eigen::Vector2d(1e-4, 0.0025).asDiagonal();
  const Eigen::Matrix<double, 2, 3> H = in.H;
  const Eigen::Matrix3d Pp = (s.cov.inverse() + H.transpose() * R.inverse() * H).inverse();
  const Eigen::Vector3d xp = s.mean + Pp * H.transpose() * R.inverse() * Eigen::Vector2d(in.nu);
  EXPECT_LT((u.cov - Pp).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((u.mean - xp).cwiseAbs().maxCoeff(), 1e-12);
  // Mahalanobis against its definition.
  const Eigen::Matrix2d S = H * s.cov * H.transpose() + R;
  EXPECT_NEAR(in.mahalanobis2, Eigen::Vector2d(in.nu).dot(S.inverse() * Eigen::Vector2d(in.nu)), 1e-9);
}

TEST(PoseEkfGate, ChiSquareQuantiles) {
  EXPECT_NEAR(chiSquareGate(1, 0.95), 3.841459, 1e-5);
  EXPECT_NEAR(chiSquareGate(1, 0.99), 6.634897, 1e-5);
  EXPECT_NEAR(chiSquareGate(2, 0.95), 5.991465, 1e-5);
  EXPECT_NEAR(chiSquareGate(2, 0.999), 13.815511, 1e-5);
  EXPECT_THROW(chiSquareGate(3, 0.95), InvalidArgument);
  EXPECT_THROW(chiSquareGate(1, 1.0), InvalidArgument);
}

TEST(PoseEkfUpdate, BearingsToThreePointsPullAnOffsetPoseToTheTruth) {
  const Pose2 truth(1.0, 2.0, 0.3);
  const std::vector<Vec2> L = {{4, 2}, {1, 5}, {-2, 0}, {3, -1}};
  PoseEkfState s = PoseEkfState::at(Pose2(1.15, 1.9, 0.33), Eigen::Vector3d(0.04, 0.04, 0.01).asDiagonal());
  std::mt19937 rng(3);
  std::normal_distribution<double> N(0.0, 0.005);
  for (int it = 0; it < 30; ++it)
    for (const Vec2& l : L) {
      const Vec2 p = truth.inverse().apply(l);
      PointMeasurement z;
      z.bearing_rad = std::atan2(p.y(), p.x()) + N(rng);
      z.bearing_sigma_rad = 0.005;
      s = applyInnovation(s, pointInnovation(s, l, z));
    }
  const PoseError e = poseError(truth, s.pose());
  EXPECT_LT(e.trans, 0.005);
  EXPECT_LT(e.rot, 0.002);
  // The covariance shrank with the information (and is still positive definite).
  EXPECT_LT(s.cov.trace(), 1e-4);
  EXPECT_GT(s.cov.determinant(), 0.0);
}

TEST(PoseEkfNoise, IncrementCovarianceGrowsWithMotionAndValidates) {
  OdometryNoise n;
  const Eigen::Matrix3d still = incrementCovariance(Pose2(), n);
  const Eigen::Matrix3d moving = incrementCovariance(Pose2(0.5, 0.0, 0.3), n);
  EXPECT_GT(still.determinant(), 0.0);
  EXPECT_GT(moving(0, 0), still(0, 0));
  EXPECT_GT(moving(2, 2), still(2, 2));
  n.trans_sigma_floor_m = 0.0;
  EXPECT_THROW(n.validate(), InvalidArgument);
  n = {};
  n.rot_sigma_per_m = -1.0;
  EXPECT_THROW(n.validate(), InvalidArgument);
}

}  // namespace
}  // namespace selfloc
