// The floor-camera renderer: the true free mask against an independent geometric test, the square's
// image against the true calibration (through the detector), determinism, textures, anti-aliasing.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <opencv2/imgproc.hpp>

#include "engine/error.h"
#include "engine/vision/floor_projection.h"
#include "sensors/floorcam/square_detection.h"
#include "sensors/sim/floorcam_render.h"

namespace selfloc::sim {
namespace {

FloorRenderOptions fast() {
  FloorRenderOptions o;
  o.supersampling = 1;
  return o;
}

TEST(FloorcamRender, TrueMaskAgreesWithTheGeometry) {
  const FloorCameraModel cam = floorCameraPreset("default");
  FloorScene scene;
  Box box;
  box.center = Vec2(1.4, 0.2);
  box.half_w = 0.2;
  box.half_h = 0.3;
  box.yaw = 0.3;
  scene.boxes.push_back(box);
  const Pose2 robot(0.5, -0.2, 0.1);
  // A box in the robot frame = the world box seen from `robot`.
  const auto frame = renderFloorCamera(scene, robot, cam, fast());
  ASSERT_EQ(frame.image.cols, 768);
  ASSERT_EQ(frame.image.rows, 576);
  ASSERT_EQ(frame.free_mask.type(), CV_8UC1);
  // Independent: the floor point of each pixel (through the true floor homography, no ray tracing).
  // Inside the box's footprint it is hidden; nearer to the camera than any point of the box it is free.
  const Eigen::Matrix3d Ginv = robotFloorHomography(cam).inverse();
  const Pose2 box_in_robot = robot.inverse() * Pose2(box.center.x(), box.center.y(), box.yaw);
  const Vec2 cam_xy(cam.x_m, cam.y_m);
  double nearest = 1e9;
  for (const auto& s : boxSides(Box{box_in_robot.translation(), box.half_w, box.half_h, box_in_robot.theta}))
    for (double f = 0; f <= 1.0; f += 0.01) nearest = std::min(nearest, (s.a + f * (s.b - s.a) - cam_xy).norm());
  int hidden = 0, free_checked = 0, occluded = 0;
  for (int v = 0; v < cam.height; v += 3)
    for (int u = 0; u < cam.width; u += 3) {
      const Eigen::Vector3d p = Ginv * Eigen::Vector3d(u, v, 1);
      const Vec2 f(p.x() / p.z(), p.y() / p.z());
      const Vec2 l = box_in_robot.inverse().apply(f);
      const bool in_footprint = std::abs(l.x()) <= box.half_w - 0.005 && std::abs(l.y()) <= box.half_h - 0.005;
      const std::uint8_t m = frame.free_mask.at<std::uint8_t>(v, u);
      if (in_footprint) {
        EXPECT_EQ(m, 0) << u << "," << v;
        ++hidden;
      } else if ((f - cam_xy).norm() < nearest - 0.005) {
        EXPECT_EQ(m, 255) << u << "," << v;
        ++free_checked;
      } else if (m == 0) {
        ++occluded;  // behind the box
      }
    }
  EXPECT_GT(hidden, 100);
  EXPECT_GT(free_checked, 1000);
  EXPECT_GT(occluded, 100);
}

TEST(FloorcamRender, TheSquareIsWhereTheTrueCalibrationPutsIt) {
  for (const std::string& name : floorCameraPresetNames()) {
    const FloorCameraModel cam = floorCameraPreset(name);
    const CalibrationSequence seq = makeCalibrationSequence(cam);
    FloorScene scene;
    scene.square = seq.square;
    FloorRenderOptions o;
    o.supersampling = 2;
    o.texture = FloorTexture::speckle;
    const auto frame = renderFloorCamera(scene, seq.robot_poses_world[0], cam, o);
    std::string why;
    const auto sq = floorcam::detectSquare(frame.image, {}, &why);
    ASSERT_TRUE(sq) << name << ": " << why;
    // The truth's frame S: vertex 0 at S (0, 0), then (s, 0), (s, s), (0, s).
    const double s = seq.square.side_m;
    const Vec2 S[4] = {{0, 0}, {s, 0}, {s, s}, {0, s}};
    for (const Vec2& q : S) {
      const Eigen::Vector3d p = vision::floorHomography(seq.truth.M) * Eigen::Vector3d(q.x(), q.y(), 1);
      const Vec2 px(p.x() / p.z(), p.y() / p.z());
      double best = 1e9;
      for (const Vec2& d : sq->vertices_px) best = std::min(best, (d - px).norm());
      EXPECT_LT(best, 0.15) << name << ": detected vertex off the true one by " << best << " px";
    }
  }
}

TEST(FloorcamRender, DeterministicTexturedNoisyAndAntiAliased) {
  const FloorCameraModel cam = floorCameraPreset("default");
  FloorScene scene;
  FloorRenderOptions o = fast();
  const auto a = renderFloorCamera(scene, Pose2(), cam, o);
  const auto b = renderFloorCamera(scene, Pose2(), cam, o);
  EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0.0);
  o.noise_seed = 8;
  const auto c = renderFloorCamera(scene, Pose2(), cam, o);
  EXPECT_GT(cv::norm(a.image, c.image, cv::NORM_L1), 0.0);
  EXPECT_EQ(cv::countNonZero(a.free_mask), 768 * 576);  // an empty floor: all free
  // Each texture gives a different picture of the same floor.
  std::vector<cv::Mat> shots;
  for (FloorTexture t : allFloorTextures()) {
    o.texture = t;
    shots.push_back(renderFloorCamera(scene, Pose2(), cam, o).image);
    cv::Scalar mean, sd;
    cv::meanStdDev(shots.back(), mean, sd);
    EXPECT_GT(sd[0], 3.0) << floorTextureName(t);  // textured, not flat
    EXPECT_LT(mean[0] + mean[1] + mean[2], 3 * 200.0) << floorTextureName(t);  // darker than the square
  }
  for (std::size_t i = 1; i < shots.size(); ++i) EXPECT_GT(cv::norm(shots[0], shots[i], cv::NORM_L1), 1e6);
  // Anti-aliasing: with supersampling and no blur or noise, the square's edge has intermediate greys.
  CalibrationSquare sq;
  sq.center_world = Vec2(1.0, 0.05);
  sq.yaw_rad = 0.3;
  scene.square = sq;
  FloorRenderOptions plain;
  plain.blur_sigma_px = 0;
  plain.noise_sigma = 0;
  plain.gradient = 0;
  plain.vignetting = 0;
  plain.texture = FloorTexture::noise;
  plain.supersampling = 4;
  cv::Mat grey;
  cv::cvtColor(renderFloorCamera(scene, Pose2(), cam, plain).image, grey, cv::COLOR_BGR2GRAY);
  int between = 0;
  for (int v = 0; v < grey.rows; ++v)
    for (int u = 0; u < grey.cols; ++u) between += grey.at<std::uint8_t>(v, u) > 150 && grey.at<std::uint8_t>(v, u) < 215;
  EXPECT_GT(between, 100);
  EXPECT_THROW(parseFloorTexture("marble"), InvalidArgument);
  EXPECT_THROW(floorCameraPreset("fisheye"), InvalidArgument);
  FloorRenderOptions bad;
  bad.supersampling = 0;
  EXPECT_THROW(renderFloorCamera(scene, Pose2(), cam, bad), InvalidArgument);
}

}  // namespace
}  // namespace selfloc::sim
