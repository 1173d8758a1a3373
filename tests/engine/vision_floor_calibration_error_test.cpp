// CAMERA.md's acceptance figure: zero for the truth itself, and exactly the offset for a calibration
// whose T is shifted or turned (a rigid error of the robot frame moves every floor point the same way).
#include <gtest/gtest.h>

#include <cmath>

#include "engine/error.h"
#include "engine/vision/floor_calibration_error.h"

namespace selfloc::vision {
namespace {

FloorCalibration downwardCamera() {
  // A camera 0.5 m up looking 45 deg down, S = the robot frame turned by 0.3 rad and moved to (0.8, 0.1).
  FloorCalibration c;
  c.image_width = 640;
  c.image_height = 480;
  const double f = 500, s = std::sqrt(0.5), h = 0.5;
  Eigen::Matrix3d K, Rt, A;
  K << f, 0, 319.5, 0, f, 239.5, 0, 0, 1;
  // Rows: the camera axes in the robot frame (x right = -y, y down-forward, z forward-down).
  Rt << 0, -1, 0, -s, 0, -s, s, 0, -s;
  A << 1, 0, 0, 0, 1, 0, 0, 0, -h;  // camera at (0, 0, h)
  const Eigen::Matrix3d G = K * Rt * A;
  Eigen::Matrix3d T;
  T << std::cos(0.3), -std::sin(0.3), 0.8, std::sin(0.3), std::cos(0.3), 0.1, 0, 0, 1;
  c.M = cameraMatrixFromHomography(G * T);
  c.T = {0.3, 0.8, 0.1};
  return c;
}

TEST(FloorCalibrationError, ZeroForTheTruthAndTheOffsetForAShiftedT) {
  const FloorCalibration truth = downwardCamera();
  const FloorError same = floorCalibrationError(truth, truth);
  EXPECT_LT(same.max_m, 1e-9);
  EXPECT_EQ(same.points, 4000u);
  FloorCalibration shifted = truth;
  shifted.T.dx_m += 0.01;
  const FloorError e = floorCalibrationError(truth, shifted);
  EXPECT_NEAR(e.max_m, 0.01, 1e-9);
  EXPECT_NEAR(e.mean_m, 0.01, 1e-9);
  // A turn of T by 0.01 rad about S's origin moves a point by 0.01 * its distance from S's origin.
  FloorCalibration turned = truth;
  turned.T.alpha_rad += 0.01;
  const FloorError t = floorCalibrationError(truth, turned);
  EXPECT_GT(t.max_m, 0.0);
  EXPECT_LT(t.max_m, 0.01 * 2.0 * std::sqrt(2.0) * 1.01 + 0.01 * 0.81);
  FloorErrorOptions bad;
  bad.range_m = 0;
  EXPECT_THROW(floorCalibrationError(truth, truth, bad), InvalidArgument);
  FloorCalibration other = truth;
  other.image_width = 100;
  EXPECT_THROW(floorCalibrationError(truth, other), InvalidArgument);
}

}  // namespace
}  // namespace selfloc::vision
