#pragma once
// The floor camera's geometry (paper 2.1, CAMERA.md section 1): the camera matrix M (eq. 4) maps the
// floor frame S to pixels, T (eq. 5) is the pose of S in the robot frame, and the composite M T^-1 maps
// a floor point of the robot frame to its pixel (eq. 6); eqs. 7-8 go back from a pixel to the floor.
// Pixels follow CAMERA.md: (0, 0) is the centre of the top-left pixel, u to the right, v down.
// Pure Eigen: no images, no files.
#include <Eigen/Core>
#include <optional>

#include "engine/pose2.h"

namespace selfloc::vision {

using Matrix34 = Eigen::Matrix<double, 3, 4>;

// Eq. 5 with the REP-103 sign (CAMERA.md): x_robot = R(alpha) x_S + (dx, dy).
struct FloorTransform {
  double alpha_rad = 0.0;
  double dx_m = 0.0;
  double dy_m = 0.0;

  Pose2 pose() const { return Pose2(dx_m, dy_m, alpha_rad); }  // the pose of S in the robot frame
  static FloorTransform fromPose(const Pose2& p) { return {p.theta, p.x, p.y}; }
};

// A calibrated floor camera: M (eq. 4, frame S -> pixel, m3 = m7 = m11 = 0 and m12 = 1 once
// normalized) and T (eq. 5), for images of image_width x image_height pixels.
struct FloorCalibration {
  int image_width = 0;
  int image_height = 0;
  Matrix34 M = Matrix34::Zero();
  FloorTransform T;

  // Throws InvalidArgument when the sizes are not positive, an entry is not finite, m3, m7 or m11 is
  // not 0, or m12 is not positive (then w' > 0 would not mean "in front of the camera").
  void validate() const;
};

// The floor part of M: columns 1, 2 and 4, so that [u' v' w'] = H [x_S y_S 1] on z_S = 0.
Eigen::Matrix3d floorHomography(const Matrix34& M);
// The 3 x 4 M of a floor homography (column 3 zero), scaled so that m12 = 1. Throws InvalidArgument when
// H(2, 2) is 0 (the origin of S on the camera's horizon), which no valid calibration has.
Matrix34 cameraMatrixFromHomography(const Eigen::Matrix3d& H);
// The composite of eq. 6 restricted to the floor: [u' v' w'] = G [x y 1] for (x, y) in the robot frame.
Eigen::Matrix3d robotFloorToPixel(const FloorCalibration& c);

// Eq. 6: the pixel of the robot-frame floor point p. nullopt when w' <= 0: the point is behind the
// camera (or on its horizon) and has no image.
std::optional<Vec2> projectToPixel(const FloorCalibration& c, const Vec2& p_robot);

// Eqs. 7-8: the robot-frame floor point seen at pixel uv. nullopt when the ray through the pixel does
// not meet the floor in front of the camera (the pixel is on or above the horizon).
std::optional<Vec2> pixelToFloor(const FloorCalibration& c, const Vec2& uv);

// Like pixelToFloor, but a ray that misses the floor, or meets it farther than max_range_m from the
// robot origin, is clipped to max_range_m along the floor direction the pixel looks at (CAMERA.md's
// polygon rule). `clipped` (optional) tells whether it was.
Vec2 pixelToFloorClipped(const FloorCalibration& c, const Vec2& uv, double max_range_m,
                         bool* clipped = nullptr);

}  // namespace selfloc::vision
