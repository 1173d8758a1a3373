// Eqs. 6-8: the forward projection of a robot-frame floor point and the inverse from a pixel, checked
// against each other and against an independent pinhole model (K, R, c) built here.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <random>

#include "engine/error.h"
#include "engine/vision/floor_projection.h"

namespace selfloc::vision {
namespace {

// A camera at height h, pitched down by `pitch`, yawed by `yaw`, seen through K; the floor homography
// robot (x, y, 1) -> pixel, and a calibration whose S frame sits at `s_in_robot`.
struct TestCamera {
  Eigen::Matrix3d K, R;  // R: camera axes (x right, y down, z forward) in the robot frame
  Eigen::Vector3d c;

  TestCamera(double f, double h, double pitch, double yaw, Eigen::Vector3d centre) : c(centre) {
    K << f, 0, 383.5, 0, f * 1.02, 287.5, 0, 0, 1;
    Eigen::Matrix3d base;
    base << 0, 0, 1, -1, 0, 0, 0, -1, 0;
    R = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()))
            .toRotationMatrix() * base;
    c.z() = h;
  }
  // Independent of the code under test: the ray through the pixel, intersected with z = 0.
  std::optional<Vec2> ray(const Vec2& uv) const {
    const Eigen::Vector3d d = R * K.inverse() * Eigen::Vector3d(uv.x(), uv.y(), 1);
    if (!(d.z() < 0)) return std::nullopt;
    const Eigen::Vector3d p = c - c.z() / d.z() * d;
    return Vec2(p.x(), p.y());
  }
  Vec2 pixel(const Vec2& p) const {
    const Eigen::Vector3d q = K * R.transpose() * (Eigen::Vector3d(p.x(), p.y(), 0) - c);
    return {q.x() / q.z(), q.y() / q.z()};
  }
  FloorCalibration calibration(const Pose2& s_in_robot) const {
    Eigen::Matrix3d A;
    A << 1, 0, -c.x(), 0, 1, -c.y(), 0, 0, -c.z();
    const Eigen::Matrix3d G = K * R.transpose() * A;
    const double ca = std::cos(s_in_robot.theta), sa = std::sin(s_in_robot.theta);
    Eigen::Matrix3d Ts;
    Ts << ca, -sa, s_in_robot.x, sa, ca, s_in_robot.y, 0, 0, 1;
    FloorCalibration cal;
    cal.image_width = 768;
    cal.image_height = 576;
    cal.M = cameraMatrixFromHomography(G * Ts);
    cal.T = FloorTransform::fromPose(s_in_robot);
    return cal;
  }
};

TEST(FloorProjection, ForwardAndInverseInvertEachOther) {
  const TestCamera cam(560, 0.6, 0.7, 0.05, {0.2, 0.03, 0});
  const FloorCalibration cal = cam.calibration(Pose2(0.9, -0.12, 0.4));
  cal.validate();
  EXPECT_DOUBLE_EQ(cal.M(2, 3), 1.0);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(0.5, 3.0), uy(-1.5, 1.5);
  int in_view = 0;
  for (int k = 0; k < 500; ++k) {
    const Vec2 p(ux(rng), uy(rng));
    const auto px = projectToPixel(cal, p);
    ASSERT_TRUE(px.has_value());
    EXPECT_NEAR((*px - cam.pixel(p)).norm(), 0.0, 1e-7);  // eq. 6 against the pinhole model
    const auto back = pixelToFloor(cal, *px);
    ASSERT_TRUE(back.has_value());
    EXPECT_NEAR((*back - p).norm(), 0.0, 1e-9);
    if (px->x() > -0.5 && px->x() < 767.5 && px->y() > -0.5 && px->y() < 575.5) ++in_view;
  }
  EXPECT_GT(in_view, 50);
  // And the other way round: pixels below the horizon to the floor and back.
  for (int v = 300; v < 576; v += 23)
    for (int u = 0; u < 768; u += 31) {
      const auto p = pixelToFloor(cal, Vec2(u, v));
      const auto truth = cam.ray(Vec2(u, v));
      ASSERT_TRUE(p && truth);
      EXPECT_NEAR((*p - *truth).norm(), 0.0, 1e-9 * (1 + truth->norm()));
      const auto q = projectToPixel(cal, *p);
      ASSERT_TRUE(q);
      EXPECT_NEAR((*q - Vec2(u, v)).norm(), 0.0, 1e-7);
    }
}

TEST(FloorProjection, BehindTheCameraAndAboveTheHorizonHaveNoImage) {
  const TestCamera cam(500, 0.5, 0.35, 0.0, {0.1, 0, 0});  // 20 deg down: the horizon is in the image
  const FloorCalibration cal = cam.calibration(Pose2(0.7, 0.1, -0.3));
  EXPECT_FALSE(projectToPixel(cal, Vec2(-1.0, 0.0)).has_value());  // behind the camera
  EXPECT_TRUE(projectToPixel(cal, Vec2(1.0, 0.0)).has_value());
  // The horizon row: v0 - f tan(pitch); well above it, no floor.
  const double v_h = 287.5 - 510 * std::tan(0.35);
  EXPECT_FALSE(pixelToFloor(cal, Vec2(383.5, v_h - 20)).has_value());
  EXPECT_FALSE(cam.ray(Vec2(383.5, v_h - 20)).has_value());
  EXPECT_TRUE(pixelToFloor(cal, Vec2(383.5, v_h + 20)).has_value());
  // Clipping: above the horizon the point goes to 10 m along the pixel's direction on the floor.
  bool clipped = false;
  const Vec2 far = pixelToFloorClipped(cal, Vec2(383.5, v_h - 20), 10.0, &clipped);
  EXPECT_TRUE(clipped);
  EXPECT_NEAR(far.norm(), 10.0, 1e-9);
  EXPECT_GT(far.x(), 9.0);  // straight ahead
  const Vec2 near = pixelToFloorClipped(cal, Vec2(383.5, 500), 10.0, &clipped);
  EXPECT_FALSE(clipped);
  EXPECT_NEAR((near - *cam.ray(Vec2(383.5, 500))).norm(), 0.0, 1e-9);
  // Just below the horizon the floor point is beyond 10 m: clipped in the same direction.
  const Vec2 edge = pixelToFloorClipped(cal, Vec2(383.5, v_h + 0.5), 10.0, &clipped);
  EXPECT_TRUE(clipped);
  EXPECT_NEAR(edge.norm(), 10.0, 1e-9);
  EXPECT_GT(edge.x(), 9.0);
}

TEST(FloorProjection, ValidateRejectsBadCalibrations) {
  const TestCamera cam(560, 0.6, 0.7, 0.0, {0.2, 0, 0});
  FloorCalibration cal = cam.calibration(Pose2(0.8, 0, 0));
  cal.validate();
  FloorCalibration bad = cal;
  bad.M(0, 2) = 1.0;  // m3
  EXPECT_THROW(bad.validate(), InvalidArgument);
  bad = cal;
  bad.M(2, 3) = -1.0;
  EXPECT_THROW(bad.validate(), InvalidArgument);
  bad = cal;
  bad.image_width = 0;
  EXPECT_THROW(bad.validate(), InvalidArgument);
  bad = cal;
  bad.T.dx_m = std::nan("");
  EXPECT_THROW(bad.validate(), InvalidArgument);
  EXPECT_THROW(cameraMatrixFromHomography(Eigen::Matrix3d::Zero()), InvalidArgument);
}

}  // namespace
}  // namespace selfloc::vision
