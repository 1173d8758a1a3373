#pragma once
// A pinhole renderer of the floor camera (paper section 2, CAMERA.md section 1): a camera fixed on the
// robot looking forward and down at a textured floor, box obstacles and walls from a floor plan, the
// white calibration square, an illumination gradient and sensor noise. Each pixel is the mean of
// supersampling^2 rays, so edges are anti-aliased and fine textures blur as in a real camera. It also
// gives the TRUE free-floor mask (CAMERA.md: a pixel is free when the ray through its centre meets the
// floor before any obstacle) and the TRUE calibration (M, T) of the camera.
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "engine/geometry/pose2.h"
#include "engine/vision/floor_projection.h"
#include "sensors/sim/floor_plan.h"

namespace selfloc::sim {

// The camera's intrinsics (pixels, CAMERA.md's pixel convention) and its pose on the robot.
struct FloorCameraModel {
  int width = 768;
  int height = 576;
  double fx_px = 560.0;
  double fy_px = 560.0;
  double cx_px = 383.5;  // principal point; (W - 1) / 2 is the image centre
  double cy_px = 287.5;
  double skew = 0.0;     // K(0, 1) / fx: the paper's non-orthogonal axes (eq. 2)
  // The optical centre in the robot frame (m) and the orientation: yaw about z (left positive), pitch
  // down from horizontal, roll about the optical axis (clockwise in the image positive).
  double x_m = 0.20;
  double y_m = 0.0;
  double z_m = 0.60;
  double yaw_rad = 0.0;
  double pitch_rad = 0.70;  // about 40 deg down
  double roll_rad = 0.0;

  void validate() const;  // InvalidArgument naming the field
  Eigen::Matrix3d K() const;
  // Columns: the camera's x (right), y (down) and z (optical axis) in the robot frame (OpenCV camera
  // axes).
  Eigen::Matrix3d R_robot_camera() const;
  Eigen::Vector3d centre_robot() const { return {x_m, y_m, z_m}; }
};

enum class FloorTexture { tiles, wood, carpet, noise, speckle };
// "tiles", "wood", "carpet", "noise", "speckle"; parse throws InvalidArgument listing the names.
const char* floorTextureName(FloorTexture t);
FloorTexture parseFloorTexture(const std::string& name);
std::vector<FloorTexture> allFloorTextures();

// The white square of the calibration (CAMERA.md): side_m, lying flat with its centre and yaw in the
// world frame.
struct CalibrationSquare {
  Vec2 center_world = Vec2::Zero();
  double yaw_rad = 0.0;
  double side_m = 0.21;
  // The four vertices in the world frame, counter-clockwise seen from above.
  std::vector<Vec2> vertices() const;
};

struct FloorRenderOptions {
  FloorTexture texture = FloorTexture::tiles;
  unsigned texture_seed = 1;     // the floor's pattern (a function of the world position)
  int supersampling = 3;         // rays per pixel along each axis (>= 1)
  double blur_sigma_px = 0.5;    // optics: Gaussian blur after sampling (0: none)
  double gradient = 0.35;        // illumination: relative brightness change across the image
  double gradient_angle_rad = 0.6;  // direction of the gradient in the image (0: brighter to the right)
  double vignetting = 0.15;      // relative darkening at the image corners
  double noise_sigma = 2.0;      // sensor noise, grey levels (0..255)
  unsigned noise_seed = 7;       // per frame: vary it between frames
  double box_height_m = 0.8;     // obstacles are vertical prisms of this height
  double wall_height_m = 2.5;
  double square_albedo = 0.92;   // the calibration square (floors stay below about 0.7)

  void validate() const;
};

// What the camera sees: obstacles of the floor plan (walls, closed doors, boxes) and an optional
// calibration square on the floor.
struct FloorScene {
  std::vector<Segment> walls;  // vertical panels of wall_height_m
  std::vector<Box> boxes;      // vertical prisms of box_height_m
  std::optional<CalibrationSquare> square;

  // Walls, the named doors closed (the others open, as the plan's route needs them) and boxes of a
  // plan. An unknown door name raises InvalidArgument.
  static FloorScene fromPlan(const FloorPlan& plan, const std::vector<std::string>& closed_doors = {});
};

struct RenderedFloorFrame {
  cv::Mat image;      // CV_8UC3, BGR (OpenCV channel order)
  cv::Mat free_mask;  // CV_8UC1: 255 where the centre ray meets the floor before any obstacle, else 0
};

// Renders the view of the camera on a robot at robot_pose_world (the robot frame in the world frame).
RenderedFloorFrame renderFloorCamera(const FloorScene& scene, const Pose2& robot_pose_world,
                                     const FloorCameraModel& camera, const FloorRenderOptions& options);

// The homography robot-frame floor point (x, y, 1) -> pixel of the camera (w' > 0 in front).
Eigen::Matrix3d robotFloorHomography(const FloorCameraModel& camera);

// The true CALIB.yaml of a calibration sequence whose first image is taken at robot_pose_world_first
// with `square` on the floor: frame S as CAMERA.md defines it (origin at the square's vertex lowest in
// that image, x_S towards the next vertex counter-clockwise), M with m12 = 1 and T the pose of S in the
// robot frame at the first image.
vision::FloorCalibration trueFloorCalibration(const FloorCameraModel& camera, const CalibrationSquare& square,
                                              const Pose2& robot_pose_world_first);

// Named cameras for tests and `floorcam simulate --camera`: "default" (f 560 px, 0.60 m high, 40 deg
// down), "wide" (f 380 px, 0.45 m, 45 deg, slightly yawed and rolled), "tele" (f 900 px, 0.90 m, 34 deg,
// off-centre, skewed principal point). All 768 x 576 and without horizon. Unknown: InvalidArgument.
FloorCameraModel floorCameraPreset(const std::string& name);
std::vector<std::string> floorCameraPresetNames();

// A calibration sequence for `camera`: the square placed flat where the optical axis meets the floor
// (turned by square_yaw_rad) with the robot at the world origin, and robot poses around it (the first
// the origin) from a fixed pattern of turns and translations, keeping only those that show the whole
// square at least margin_px inside the image. Throws InvalidArgument when fewer than min_views remain.
struct CalibrationSequenceSpec {
  CalibrationSquare square;  // centre is set by makeCalibrationSequence
  double square_yaw_rad = 0.35;
  double margin_px = 12.0;
  int max_views = 8;
  int min_views = 4;
};
struct CalibrationSequence {
  CalibrationSquare square;
  std::vector<Pose2> robot_poses_world;  // [0] is the origin: poses relative to the first image
  vision::FloorCalibration truth;
};
CalibrationSequence makeCalibrationSequence(const FloorCameraModel& camera, const CalibrationSequenceSpec& spec = {});

}  // namespace selfloc::sim
