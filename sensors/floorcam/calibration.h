#pragma once
// The floor camera's two-phase calibration (paper 2.1, CAMERA.md section 1).
//   Phase 1 (eq. 4): M from the square's vertices in the first image, which define frame S: linear
//   least squares, then Levenberg-Marquardt on the reprojection error.
//   Phase 2 (eq. 5): T = (alpha, dx, dy) from the images taken at known robot poses, by minimizing the
//   floor distance between the vertices seen in each image, carried by the robot's motion, and the
//   square's vertices in S.
//   Finally M and T are refined together on the reprojection error of every vertex of every image
//   (the same model: pixel = M T^-1 P_i^-1 T q_j), which uses all the images for M, not only the first.
#include <array>
#include <string>
#include <vector>

#include "engine/pose2.h"
#include "engine/vision/floor_projection.h"
#include "sensors/floorcam/homography_estimation.h"

namespace selfloc::floorcam {

struct CalibrationOptions {
  double square_side_m = 0.21;   // the paper's 21 cm square
  int min_images = 4;            // CAMERA.md
  int max_iterations = 200;      // Levenberg-Marquardt, each stage
  bool joint_refinement = true;  // the final refinement of M and T together
  // The poses determine T when the floor-distance residuals change by at least this much (metres per
  // metre of dx, dy and per radian of alpha) in every direction of (alpha, dx, dy): the smallest
  // singular value of their Jacobian, per vertex. All-identical poses give 0; pure translations give 0
  // in (dx, dy); a 2 deg turn gives about 0.035.
  double min_pose_information = 0.01;
  HomographyFitOptions homography;
  void validate() const;
};

// One calibration image: its name (for messages), the square's vertices (any start, counter-clockwise
// on the displayed image) and the robot's pose in the frame of the robot at the first image.
struct CalibrationView {
  std::string name;
  std::array<Vec2, 4> vertices_px;
  Pose2 robot_pose;
};

struct CalibrationResult {
  vision::FloorCalibration calibration;
  double phase1_rms_px = 0.0;        // M on the first image's vertices
  double phase2_rms_m = 0.0;         // floor distance of the vertices after T (phase 2)
  double rms_reprojection_px = 0.0;  // every vertex of every image, final M and T
  double max_reprojection_px = 0.0;
  double pose_information = 0.0;     // see CalibrationOptions::min_pose_information
  std::vector<double> view_rms_px;   // per view, final
};

// Calibrates from views[0] (frame S, the first image) and the rest. Throws InvalidArgument naming the
// problem: fewer than min_images views, image sizes not positive, a degenerate square, or poses that
// cannot determine T. Poses are taken relative to views[0].robot_pose (normally the identity).
CalibrationResult calibrateFloorCamera(const std::vector<CalibrationView>& views, int image_width,
                                       int image_height, const CalibrationOptions& options = {});

// The square's vertices of the first image ordered as CAMERA.md's frame S: the vertex with the largest v
// (within 1 px: the smaller u) first, then counter-clockwise on the displayed image.
std::array<Vec2, 4> orderAsFrameS(const std::array<Vec2, 4>& vertices_ccw);

}  // namespace selfloc::floorcam
