#include "engine/geometry/pose2.h"

#include <gtest/gtest.h>

#include <random>

namespace selfloc {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(Pose2, WrapAngleIsHalfOpen) {
  EXPECT_DOUBLE_EQ(wrapAngle(kPi), kPi);
  EXPECT_DOUBLE_EQ(wrapAngle(-kPi), kPi);
  EXPECT_NEAR(wrapAngle(3 * kPi), kPi, 1e-12);
  EXPECT_NEAR(wrapAngle(2 * kPi + 0.1), 0.1, 1e-12);
  EXPECT_NEAR(wrapAngle(-2 * kPi - 0.1), -0.1, 1e-12);
}

TEST(Pose2, ComposeAppliesRightThenLeft) {
  const Pose2 a(1, 2, kPi / 2), b(3, 0, 0);
  const Pose2 ab = a * b;
  EXPECT_NEAR(ab.x, 1, 1e-12);
  EXPECT_NEAR(ab.y, 5, 1e-12);
  EXPECT_NEAR(ab.theta, kPi / 2, 1e-12);
  const Vec2 p(0.5, -1);
  EXPECT_TRUE(ab.apply(p).isApprox(a.apply(b.apply(p)), 1e-12));
}

TEST(Pose2, InverseAndRelativePose) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-5, 5), r(-kPi, kPi);
  for (int k = 0; k < 100; ++k) {
    const Pose2 gi(u(rng), u(rng), r(rng)), gj(u(rng), u(rng), r(rng));
    const Pose2 id = gi * gi.inverse();
    EXPECT_NEAR(id.x, 0, 1e-12);
    EXPECT_NEAR(id.y, 0, 1e-12);
    EXPECT_NEAR(id.theta, 0, 1e-12);
    const Pose2 tij = relativePose(gi, gj);
    const Pose2 back = gi * tij;
    EXPECT_NEAR(back.x, gj.x, 1e-12);
    EXPECT_NEAR(back.y, gj.y, 1e-12);
    EXPECT_NEAR(wrapAngle(back.theta - gj.theta), 0, 1e-12);
  }
}

TEST(Pose2, PoseErrorMeasuresTheResidualMotion) {
  const Pose2 truth(1, 1, 0.3);
  const Pose2 est = truth * Pose2(0.1, 0, 0.02);
  const PoseError e = poseError(truth, est);
  EXPECT_NEAR(e.trans, 0.1, 1e-12);
  EXPECT_NEAR(e.rot, 0.02, 1e-12);
}

// The inner loops rely on PoseApplier giving Pose2::apply's and Pose2::rotate's bits exactly: the
// results at every thread count and before and after it must not move by a last bit.
TEST(Pose2, PoseApplierIsBitForBitApplyAndRotate) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-20.0, 20.0), a(-4.0, 4.0);
  for (int k = 0; k < 1000; ++k) {
    const Pose2 T(u(rng), u(rng), a(rng));
    const Vec2 p(u(rng), u(rng));
    const PoseApplier apply(T);
    EXPECT_EQ(apply(p), T.apply(p));
    EXPECT_EQ(apply.rotate(p), T.rotate(p));
  }
}

}  // namespace
}  // namespace selfloc
