// The two-phase calibration (paper 2.1): exact recovery from exact vertices, CAMERA.md's acceptance on
// rendered calibration sequences of three different cameras (detection included), and the errors.
#include <gtest/gtest.h>

#include <chrono>
#include <random>

#include "engine/error.h"
#include "engine/vision/floor_calibration_error.h"
#include "sensors/floorcam/calibration.h"
#include "sensors/floorcam/square_detection.h"
#include "sensors/sim/floorcam_render.h"

namespace selfloc::floorcam {
namespace {

// The square's exact image at each pose of the sequence, starting at vertex `start` (so the labels of
// later views are not those of the first).
std::vector<CalibrationView> exactViews(const sim::FloorCameraModel& cam, const sim::CalibrationSquare& sq,
                                        const std::vector<Pose2>& poses) {
  const Eigen::Matrix3d G = sim::robotFloorHomography(cam);
  std::vector<CalibrationView> views;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    CalibrationView v;
    v.name = "view" + std::to_string(i);
    v.robot_pose = poses[i];
    const auto w = sq.vertices();
    for (int j = 0; j < 4; ++j) {
      const Vec2 r = poses[i].inverse().apply(w[(j + i) % 4]);
      const Eigen::Vector3d q = G * Eigen::Vector3d(r.x(), r.y(), 1);
      v.vertices_px[j] = Vec2(q.x() / q.z(), q.y() / q.z());
    }
    views.push_back(v);
  }
  return views;
}

TEST(FloorcamCalibration, ExactVerticesGiveTheExactCalibration) {
  for (const std::string& name : sim::floorCameraPresetNames()) {
    const sim::FloorCameraModel cam = sim::floorCameraPreset(name);
    const sim::CalibrationSequence seq = sim::makeCalibrationSequence(cam);
    const CalibrationResult r = calibrateFloorCamera(exactViews(cam, seq.square, seq.robot_poses_world), cam.width,
                                                     cam.height);
    EXPECT_LT(r.rms_reprojection_px, 1e-6) << name;
    // The same frame S as the truth (CAMERA.md's vertex rule), so M and T themselves agree.
    EXPECT_LT((r.calibration.M - seq.truth.M).norm() / seq.truth.M.norm(), 1e-8) << name;
    EXPECT_NEAR(r.calibration.T.alpha_rad, seq.truth.T.alpha_rad, 1e-8) << name;
    EXPECT_NEAR(r.calibration.T.dx_m, seq.truth.T.dx_m, 1e-8) << name;
    EXPECT_NEAR(r.calibration.T.dy_m, seq.truth.T.dy_m, 1e-8) << name;
    EXPECT_LT(vision::floorCalibrationError(seq.truth, r.calibration).max_m, 1e-7) << name;
  }
}

TEST(FloorcamCalibration, LargeTurnsRelabelTheVertices) {
  // Turns of 60-80 deg with the square still in view: its lowest vertex is another one in those views.
  sim::FloorCameraModel cam = sim::floorCameraPreset("wide");
  sim::CalibrationSquare sq;
  sq.center_world = Vec2(0.9, 0.0);
  const std::vector<Pose2> poses = {{0, 0, 0}, {0.9 - 0.9 * std::cos(1.2), -0.9 * std::sin(1.2), 1.2},
                                    {0.9 - 0.9 * std::cos(-1.0), -0.9 * std::sin(-1.0), -1.0}, {-0.1, 0.05, 0.1},
                                    {0.0, 0.0, 0.3}};
  const CalibrationResult r = calibrateFloorCamera(exactViews(cam, sq, poses), cam.width, cam.height);
  const vision::FloorCalibration truth = sim::trueFloorCalibration(cam, sq, poses[0]);
  EXPECT_LT(vision::floorCalibrationError(truth, r.calibration).max_m, 1e-7);
}

TEST(FloorcamCalibration, RenderedSequencesMeetTheAcceptanceOnThreeCameras) {
  // Rendered with 2 x 2 supersampling (the detector sees anti-aliased edges, blur and noise); three
  // cameras of different heights, tilts and focal lengths (380, 560, 900 px).
  for (const std::string& name : sim::floorCameraPresetNames()) {
    const sim::FloorCameraModel cam = sim::floorCameraPreset(name);
    sim::CalibrationSequenceSpec spec;
    spec.max_views = 6;
    const sim::CalibrationSequence seq = sim::makeCalibrationSequence(cam, spec);
    sim::FloorScene scene;
    scene.square = seq.square;
    sim::FloorRenderOptions ro;
    ro.supersampling = 2;
    ro.texture = name == "wide" ? sim::FloorTexture::wood : name == "tele" ? sim::FloorTexture::carpet : sim::FloorTexture::tiles;
    std::vector<CalibrationView> views;
    double detect_ms = 0;
    for (std::size_t i = 0; i < seq.robot_poses_world.size(); ++i) {
      ro.noise_seed = 100 + static_cast<unsigned>(i);
      const auto frame = sim::renderFloorCamera(scene, seq.robot_poses_world[i], cam, ro);
      const auto t0 = std::chrono::steady_clock::now();
      std::string why;
      const auto sq = detectSquare(frame.image, {}, &why);
      detect_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      ASSERT_TRUE(sq.has_value()) << name << " view " << i << ": " << why;
      views.push_back({"view" + std::to_string(i), sq->vertices_px, seq.robot_poses_world[i]});
    }
    const auto t0 = std::chrono::steady_clock::now();
    const CalibrationResult r = calibrateFloorCamera(views, cam.width, cam.height);
    const double fit_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const vision::FloorError e = vision::floorCalibrationError(seq.truth, r.calibration);
    std::printf("[ calibration ] camera %-7s %zu views: floor error max %.2f mm mean %.2f mm (within 2 m, %zu points); "
                "reprojection rms %.3f px; detection %.1f ms, estimation %.2f ms\n",
                name.c_str(), views.size(), 1e3 * e.max_m, 1e3 * e.mean_m, e.points, r.rms_reprojection_px, detect_ms,
                fit_ms);
    EXPECT_LT(e.max_m, 0.01) << name;  // CAMERA.md: below 1 cm
    EXPECT_LT(r.rms_reprojection_px, 0.3) << name;
  }
}

TEST(FloorcamCalibration, ErrorsNameTheProblem) {
  const sim::FloorCameraModel cam = sim::floorCameraPreset("default");
  const sim::CalibrationSequence seq = sim::makeCalibrationSequence(cam);
  auto message = [&](const std::vector<Pose2>& poses) -> std::string {
    try {
      calibrateFloorCamera(exactViews(cam, seq.square, poses), cam.width, cam.height);
    } catch (const InvalidArgument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message({{0, 0, 0}, {-0.1, 0, 0}, {0, 0, 0.1}}).find("at least 4 images"), std::string::npos);
  EXPECT_NE(message({{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}}).find("cannot determine T"), std::string::npos);
  // Translations only: alpha is fixed but not where S sits relative to the turning centre.
  EXPECT_NE(message({{0, 0, 0}, {-0.1, 0, 0}, {-0.05, 0.05, 0}, {0.05, -0.05, 0}}).find("cannot determine T"),
            std::string::npos);
  // Turns about one point only: the direction of S is not fixed.
  EXPECT_NE(message({{0, 0, 0}, {0, 0, 0.2}, {0, 0, -0.2}, {0, 0, 0.1}}).find("cannot determine T"), std::string::npos);
  // A turn and a translation suffice.
  EXPECT_EQ(message({{0, 0, 0}, {-0.1, 0, 0}, {0, 0, 0.2}, {0, 0, 0}}), "");
  CalibrationOptions bad;
  bad.square_side_m = -1;
  EXPECT_THROW(calibrateFloorCamera(exactViews(cam, seq.square, seq.robot_poses_world), cam.width, cam.height, bad),
               InvalidArgument);
}

}  // namespace
}  // namespace selfloc::floorcam
