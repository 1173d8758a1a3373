// The floor analysis on frames of floorcal's renderer (sensors/sim/floorcam_render): five floor
// textures with box obstacles, an illumination gradient, vignetting and sensor noise, scored as
// CAMERA.md's acceptance does: the mask against the true free floor (IoU >= 0.95 on average), the
// polygon drawn through the true calibration against the true region holding the floor sample, holes
// filled (>= 0.80). A half-size camera keeps the test quick.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "engine/error.h"
#include "sensors/floorcam/floor_analysis.h"
#include "sensors/floorcam/floor_mapping.h"
#include "sensors/floorcam/free_floor_polygon.h"
#include "sensors/sim/floorcam_render.h"

namespace selfloc::floorcam {
namespace {

double iou(const cv::Mat& a, const cv::Mat& b) {
  const double inter = cv::countNonZero(a & b), uni = cv::countNonZero(a | b);
  return uni > 0 ? inter / uni : 1.0;
}

cv::Mat sampleRegionFilled(const cv::Mat& free_mask) {
  cv::Mat labels;
  cv::connectedComponents(free_mask, labels, 8, CV_32S);
  const cv::Rect r = floorSampleRect(free_mask.cols, free_mask.rows);
  const int label = labels.at<int>(r.y + r.height / 2, r.x + r.width / 2);
  cv::Mat out(free_mask.size(), CV_8U, cv::Scalar(0));
  if (!label) return out;
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(labels == label, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  cv::drawContours(out, contours, -1, cv::Scalar(255), cv::FILLED);
  return out;
}

sim::FloorCameraModel halfCamera() {
  sim::FloorCameraModel c;
  c.width = 384;
  c.height = 288;
  c.fx_px = c.fy_px = 280.0;
  c.cx_px = 191.5;
  c.cy_px = 143.5;
  return c;
}

TEST(FloorAnalysisRendered, FiveTexturesWithBoxes) {
  const sim::FloorCameraModel cam = halfCamera();
  const vision::FloorCalibration truth = sim::makeCalibrationSequence(cam).truth;
  sim::FloorScene scene;
  scene.boxes = {{Vec2(1.4, 0.45), 0.15, 0.2, 0.3}, {Vec2(2.2, -0.6), 0.25, 0.12, -0.5}, {Vec2(3.0, 0.2), 0.2, 0.2, 0.0}};
  double mask_sum = 0, poly_sum = 0;
  int n = 0;
  for (const sim::FloorTexture t : sim::allFloorTextures()) {
    sim::FloorRenderOptions ro;
    ro.texture = t;
    ro.supersampling = 2;
    const auto frame = sim::renderFloorCamera(scene, Pose2(), cam, ro);
    ASSERT_LT(cv::countNonZero(frame.free_mask), static_cast<int>(frame.free_mask.total()));  // boxes in view
    FloorAnalyzer analyzer;
    const FloorAnalysis a = analyzer.analyze(frame.image);
    const double mi = iou(a.mask, frame.free_mask);
    const double pi = iou(polygonMask(polygonToFloor(a.polygon_px, truth), truth), sampleRegionFilled(frame.free_mask));
    EXPECT_GE(mi, 0.90) << sim::floorTextureName(t);
    EXPECT_GE(pi, 0.80) << sim::floorTextureName(t);
    EXPECT_NEAR(a.free_fraction, cv::countNonZero(a.mask) / double(a.mask.total()), 1e-12);
    mask_sum += mi;
    poly_sum += pi;
    ++n;
  }
  EXPECT_GE(mask_sum / n, 0.95);
  EXPECT_GE(poly_sum / n, 0.80);
}

// The true mask mapped into the vote grid puts obstacle cells at the boxes and free cells between the
// robot and them.
TEST(FloorMapping, TrueMaskMarksTheBox) {
  const sim::FloorCameraModel cam = halfCamera();
  const vision::FloorCalibration truth = sim::makeCalibrationSequence(cam).truth;
  sim::FloorScene scene;
  scene.boxes = {{Vec2(1.5, 0.0), 0.2, 0.3, 0.0}};  // its near face at x = 1.3 m
  sim::FloorRenderOptions ro;
  ro.supersampling = 1;
  const Pose2 pose(2.0, 1.0, 0.5);  // the robot somewhere in the world; the box moves with it
  scene.boxes[0].center = pose.apply(scene.boxes[0].center);
  scene.boxes[0].yaw = 0.5;
  const auto frame = sim::renderFloorCamera(scene, pose, cam, ro);
  VoteGrid grid;
  const auto stats = voteFloorMask(grid, frame.free_mask, truth, pose);
  for (int k = 0; k < 3; ++k) voteFloorMask(grid, frame.free_mask, truth, pose);  // votes need repeats
  EXPECT_GT(stats.hits, 5u);
  EXPECT_EQ(grid.state(grid.worldToCell(pose.apply(Vec2(1.32, 0.0)))), CellState::Obstacle);
  EXPECT_EQ(grid.state(grid.worldToCell(pose.apply(Vec2(1.0, 0.0)))), CellState::Free);
  EXPECT_THROW(voteFloorMask(grid, cv::Mat(10, 10, CV_8U), truth, pose), InvalidArgument);
}

}  // namespace
}  // namespace selfloc::floorcam
