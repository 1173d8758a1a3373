// The plane-to-image estimator of the calibration (least squares then Levenberg-Marquardt) against
// exact data, against OpenCV's cv::findHomography (method 0: least squares then its LM refinement) on
// noisy floor correspondences, and on the real chessboard views of Debian's opencv-doc.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "engine/error.h"
#include "engine/vision/floor_calibration_error.h"
#include "sensors/floorcam/homography_estimation.h"
#include "sensors/sim/floorcam_render.h"

namespace selfloc::floorcam {
namespace {

Vec2 apply(const Eigen::Matrix3d& H, const Vec2& p) {
  const Eigen::Vector3d q = H * Eigen::Vector3d(p.x(), p.y(), 1);
  return {q.x() / q.z(), q.y() / q.z()};
}

Eigen::Matrix3d fromCv(const cv::Mat& m) {
  Eigen::Matrix3d H;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) H(r, c) = m.at<double>(r, c);
  return H;
}

vision::FloorCalibration calibrationOf(const Eigen::Matrix3d& G, int w, int h) {
  vision::FloorCalibration c;
  c.image_width = w;
  c.image_height = h;
  c.M = vision::cameraMatrixFromHomography(G);
  return c;  // T = identity: frame S is the robot frame
}

TEST(FloorcamHomography, ExactCorrespondencesGiveTheExactMap) {
  for (const std::string& name : sim::floorCameraPresetNames()) {
    const Eigen::Matrix3d G = sim::robotFloorHomography(sim::floorCameraPreset(name));
    const Eigen::Matrix3d Gn = G / G(2, 2);
    // The calibration's case: the 4 vertices of a 21 cm square; and 30 scattered floor points.
    std::vector<Vec2> plane = {{0.8, -0.1}, {0.95, 0.05}, {0.8, 0.2}, {0.65, 0.05}};
    for (int k = 0; k < 2; ++k) {
      std::vector<Vec2> image;
      for (const auto& p : plane) image.push_back(apply(G, p));
      const HomographyFit fit = fitHomography(plane, image);
      EXPECT_LT((fit.H - Gn).norm() / Gn.norm(), 1e-9) << name;
      EXPECT_LT(fit.rms_px, 1e-7);
      std::mt19937 rng(5);
      std::uniform_real_distribution<double> ux(0.6, 2.0), uy(-0.7, 0.7);
      plane.clear();
      for (int i = 0; i < 30; ++i) plane.emplace_back(ux(rng), uy(rng));
    }
  }
}

TEST(FloorcamHomography, DegenerateInputIsAnError) {
  std::vector<Vec2> line = {{0, 0}, {1, 1}, {2, 2}, {3, 3}, {4, 4}};
  std::vector<Vec2> img = {{0, 0}, {10, 1}, {20, 2}, {30, 3}, {40, 4}};
  EXPECT_THROW(fitHomography(line, img), InvalidArgument);
  EXPECT_THROW(fitHomography({{0, 0}, {1, 0}, {0, 1}}, {{0, 0}, {1, 0}, {0, 1}}), InvalidArgument);
  EXPECT_THROW(fitHomography({{0, 0}, {1, 0}, {0, 1}, {1, 1}}, {{0, 0}, {1, 0}, {0, 1}}), InvalidArgument);
  EXPECT_THROW(fitHomography({{0, 0}, {1, 0}, {0, 1}, {1, std::nan("")}}, {{0, 0}, {1, 0}, {0, 1}, {1, 1}}),
               InvalidArgument);
}

// 0.5 px noise on 12 floor points seen by each camera preset: the floor error (CAMERA.md: max over
// points within 2 m, in view) of our map against cv::findHomography(method 0), which also ends with an
// LM refinement of the reprojection error. Both estimate the same maximum-likelihood map, so ours must
// be no worse on average over the trials.
TEST(FloorcamHomography, NoWorseThanOpenCvOnNoisyFloorCorrespondences) {
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.5);
  double ours = 0, theirs = 0;
  int trials = 0;
  for (const std::string& name : sim::floorCameraPresetNames()) {
    const sim::FloorCameraModel cam = sim::floorCameraPreset(name);
    const Eigen::Matrix3d G = sim::robotFloorHomography(cam);
    const vision::FloorCalibration truth = calibrationOf(G, cam.width, cam.height);
    std::uniform_real_distribution<double> uu(20, cam.width - 20), uv(cam.height * 0.3, cam.height - 20);
    for (int t = 0; t < 10; ++t) {
      std::vector<Vec2> plane, image;
      std::vector<cv::Point2d> cp, ci;
      while (plane.size() < 12) {
        const Vec2 px(uu(rng), uv(rng));
        const auto p = vision::pixelToFloor(truth, px);
        if (!p) continue;
        plane.push_back(*p);
        image.push_back(px + Vec2(noise(rng), noise(rng)));
        cp.emplace_back(p->x(), p->y());
        ci.emplace_back(image.back().x(), image.back().y());
      }
      const Eigen::Matrix3d mine = fitHomography(plane, image).H;
      const Eigen::Matrix3d cv = fromCv(cv::findHomography(cp, ci, 0));
      vision::FloorErrorOptions eo;
      eo.samples = 500;
      ours += vision::floorCalibrationError(truth, calibrationOf(mine, cam.width, cam.height), eo).max_m;
      theirs += vision::floorCalibrationError(truth, calibrationOf(cv, cam.width, cam.height), eo).max_m;
      ++trials;
    }
  }
  std::printf("[ floor error ] 0.5 px noise, 12 points, %d trials: ours %.5f m, cv::findHomography %.5f m (mean of max)\n",
              trials, ours / trials, theirs / trials);
  EXPECT_LE(ours, theirs * 1.001);
}

// A real camera: the 14 chessboard views of opencv-doc (9 x 6 inner corners). Per view, the map from
// the board plane to the image fitted by our estimator and by OpenCV on the same corners.
TEST(FloorcamHomography, RealChessboardViewsWithinFivePercentOfOpenCv) {
  const std::string dir = "/usr/share/doc/opencv-doc/examples/data/";
  if (!std::filesystem::exists(dir + "left01.jpg")) GTEST_SKIP() << "opencv-doc's left01.jpg ... left14.jpg are absent";
  int views = 0;
  double ours_sum = 0, cv_sum = 0;
  for (int k = 1; k <= 14; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "left%02d.jpg", k);
    const cv::Mat img = cv::imread(dir + name, cv::IMREAD_GRAYSCALE);
    if (img.empty()) continue;
    std::vector<cv::Point2f> corners;
    if (!cv::findChessboardCorners(img, cv::Size(9, 6), corners)) continue;
    cv::cornerSubPix(img, corners, cv::Size(11, 11), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
    std::vector<Vec2> plane, image;
    std::vector<cv::Point2d> cp, ci;
    for (int i = 0; i < 54; ++i) {
      plane.emplace_back(i % 9, i / 9);  // board units (squares)
      image.emplace_back(corners[i].x, corners[i].y);
      cp.emplace_back(i % 9, i / 9);
      ci.emplace_back(corners[i].x, corners[i].y);
    }
    const HomographyFit ours = fitHomography(plane, image);
    const Eigen::Matrix3d cvH = fromCv(cv::findHomography(cp, ci, 0));
    double s = 0;
    for (double e : reprojectionErrors(cvH, plane, image)) s += e * e;
    const double cv_rms = std::sqrt(s / 54);
    EXPECT_LE(ours.rms_px, 1.05 * cv_rms) << name;
    ours_sum += ours.rms_px;
    cv_sum += cv_rms;
    ++views;
  }
  ASSERT_GE(views, 10) << "findChessboardCorners found the board in too few views";
  std::printf("[ chessboard ] %d views: mean reprojection rms ours %.4f px, OpenCV %.4f px\n", views,
              ours_sum / views, cv_sum / views);
}

}  // namespace
}  // namespace selfloc::floorcam
