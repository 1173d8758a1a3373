// The floor analysis (paper 2.2) on synthetic frames made here: textured floors under an illumination
// gradient with uniform obstacles of known extent; the OpenCV composition of eq. 9 against the
// reference; HSL against OpenCV's HLS.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "engine/error.h"
#include "engine/vision/moment_image.h"
#include "sensors/floorcam/floor_analysis.h"
#include "sensors/floorcam/hsl.h"
#include "sensors/floorcam/opencv_moments.h"

namespace selfloc::floorcam {
namespace {

double iou(const cv::Mat& a, const cv::Mat& b) {
  const double inter = cv::countNonZero(a & b), uni = cv::countNonZero(a | b);
  return uni > 0 ? inter / uni : 1.0;
}

// A floor of the given base colour with blotches (a smooth random field) and per-pixel grain, a
// gradient of `gradient` relative brightness across the image, and `boxes` uniform obstacles.
struct Synthetic {
  cv::Mat image, free_mask;
};
Synthetic makeFrame(cv::Scalar floor_bgr, double blotch, double grain, double gradient, unsigned seed,
                    const std::vector<std::pair<cv::Rect, cv::Scalar>>& boxes) {
  const int W = 384, H = 288;
  std::mt19937 rng(seed);
  cv::Mat coarse(H / 16, W / 16, CV_32F);
  cv::randu(coarse, -1.0, 1.0);
  cv::Mat field;
  cv::resize(coarse, field, {W, H}, 0, 0, cv::INTER_CUBIC);
  cv::Mat fine(H, W, CV_32F);
  cv::randn(fine, 0.0, 1.0);
  Synthetic s;
  s.image.create(H, W, CV_8UC3);
  s.free_mask = cv::Mat(H, W, CV_8U, cv::Scalar(255));
  for (auto& [r, c] : boxes) s.free_mask(r).setTo(0);
  std::normal_distribution<double> noise(0.0, 2.0);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const double g = 1.0 + gradient * ((u + v) / double(W + H) - 0.5);
      cv::Scalar col = floor_bgr;
      double texture = 1.0 + blotch * field.at<float>(v, u) + grain * fine.at<float>(v, u);
      for (auto& [r, c] : boxes)
        if (r.contains({u, v})) {
          col = c;
          texture = 1.0;
        }
      for (int ch = 0; ch < 3; ++ch)
        s.image.at<cv::Vec3b>(v, u)[ch] = cv::saturate_cast<std::uint8_t>(col[ch] * texture * g + noise(rng));
    }
  return s;
}

TEST(FloorAnalysis, FindsUniformObstaclesOnTexturedFloors) {
  const std::vector<std::pair<cv::Rect, cv::Scalar>> boxes = {
      {{40, 30, 80, 90}, {40, 60, 160}}, {{250, 60, 70, 120}, {140, 140, 150}}, {{150, 10, 60, 40}, {30, 30, 30}}};
  struct Floor {
    cv::Scalar bgr;
    double blotch, grain, gradient;
  };
  const Floor floors[] = {{{110, 128, 143}, 0.08, 0.05, 0.3},  // tile-like beige, gradient
                          {{40, 80, 128}, 0.15, 0.08, 0.2},    // wood-like brown
                          {{112, 84, 76}, 0.05, 0.20, 0.3},    // carpet: strong fine grain
                          {{100, 115, 110}, 0.0, 0.10, 0.35}}; // fine noise only
  unsigned seed = 3;
  for (const Floor& f : floors) {
    const Synthetic s = makeFrame(f.bgr, f.blotch, f.grain, f.gradient, seed++, boxes);
    FloorAnalysisOptions o;
    o.min_region_px = 100;
    FloorAnalyzer analyzer(o);
    const FloorAnalysis a = analyzer.analyze(s.image);
    ASSERT_EQ(a.mask.size(), s.image.size());
    ASSERT_EQ(a.mask.type(), CV_8UC1);
    EXPECT_GE(iou(a.mask, s.free_mask), 0.95) << "floor " << seed;
    if (std::getenv("FLOORCAM_DEBUG_DIR")) {
      const std::string d = std::getenv("FLOORCAM_DEBUG_DIR");
      cv::imwrite(d + "/syn" + std::to_string(seed) + "_img.png", s.image);
      cv::imwrite(d + "/syn" + std::to_string(seed) + "_mask.png", a.mask);
      cv::imwrite(d + "/syn" + std::to_string(seed) + "_ov.png", maskOverlay(s.image, a));
      std::printf("sample l %.3f s %.3f h %.1f ls %.3f ss %.3f hs %.1f mm %.0f %.0f %.0f\n", a.sample.l, a.sample.s,
                  a.sample.h_deg, a.sample.l_spread, a.sample.s_spread, a.sample.h_spread_deg, a.sample.moment_max[0],
                  a.sample.moment_max[1], a.sample.moment_max[2]);
    }
    EXPECT_NEAR(a.free_fraction, cv::countNonZero(a.mask) / double(a.mask.total()), 1e-12);
    EXPECT_GE(a.polygon_px.size(), 3u);
    EXPECT_GT(a.analyze_ms, 0.0);
    // Only 0 and 255 in the mask.
    EXPECT_EQ(cv::countNonZero(a.mask == 0) + cv::countNonZero(a.mask == 255), static_cast<int>(a.mask.total()));
  }
}

TEST(FloorAnalysis, PolygonEnclosesTheSampleRegion) {
  const Synthetic s = makeFrame({110, 128, 143}, 0.08, 0.05, 0.2, 9, {{{0, 0, 384, 100}, {40, 40, 160}}});
  FloorAnalyzer analyzer;
  const FloorAnalysis a = analyzer.analyze(s.image);
  cv::Mat poly(s.image.size(), CV_8U, cv::Scalar(0));
  cv::fillPoly(poly, std::vector<std::vector<cv::Point>>{a.polygon_px}, cv::Scalar(255));
  EXPECT_GE(iou(poly, s.free_mask), 0.95);
}

TEST(FloorAnalysis, BadImages) {
  FloorAnalyzer analyzer;
  EXPECT_THROW(analyzer.analyze(cv::Mat()), InvalidArgument);
  EXPECT_THROW(analyzer.analyze(cv::Mat(100, 100, CV_8UC1, cv::Scalar(3))), InvalidArgument);
  EXPECT_THROW(analyzer.analyze(cv::Mat(100, 100, CV_16UC3, cv::Scalar(3))), InvalidArgument);
  EXPECT_THROW(analyzer.analyze(cv::Mat(40, 100, CV_8UC3, cv::Scalar(3))), InvalidArgument);
  FloorAnalysisOptions o;
  o.morphology_px = 4;
  EXPECT_THROW(FloorAnalyzer{o}, InvalidArgument);
  o = {};
  o.threshold.moment_percentile = 2;
  EXPECT_THROW(FloorAnalyzer{o}, InvalidArgument);
}

TEST(OpenCvMoments, AgreesWithTheReference) {
  for (int window : {3, 7}) {
    cv::Mat img(61, 83, CV_8UC3);
    cv::randu(img, 0, 256);
    img(cv::Rect(10, 10, 30, 20)).setTo(cv::Scalar(0, 255, 7));  // flat and extreme areas too
    const MomentImage ref = momentImageReference({img.data, img.cols, img.rows, 3, static_cast<std::ptrdiff_t>(img.step[0])}, window);
    OpenCvMoments cvm;
    OpenCvMomentsWork work;
    momentsOpenCv(img, window, cvm, work);
    for (int v = 0; v < img.rows; ++v)
      for (int u = 0; u < img.cols; ++u)
        for (int c = 0; c < 3; ++c) {
          const float rm = ref.mean[ref.index(u, v, c)], rm4 = ref.moment4[ref.index(u, v, c)];
          ASSERT_NEAR(cvm.mean.at<cv::Vec3f>(v, u)[c], rm, 1e-3) << u << "," << v;
          // float cancellation in E4 - 4 m E3 + ...: errors of a few ulps of 128^4
          ASSERT_NEAR(cvm.moment4.at<cv::Vec3f>(v, u)[c], rm4, 300.0 + 1e-5 * rm4) << u << "," << v;
        }
  }
}

TEST(Hsl, AgreesWithOpenCvHls) {
  cv::Mat img(32, 32, CV_32FC3);
  cv::randu(img, 0.0, 255.0);
  img.at<cv::Vec3f>(0, 0) = {50, 50, 50};  // grey
  cv::Mat scaled = img / 255.0, hls;
  cv::cvtColor(scaled, hls, cv::COLOR_BGR2HLS);
  std::vector<float> h(img.total()), s(img.total()), l(img.total());
  bgrToHsl(img.ptr<float>(), img.total(), h.data(), s.data(), l.data());
  for (int i = 0; i < static_cast<int>(img.total()); ++i) {
    const cv::Vec3f e = hls.at<cv::Vec3f>(i / 32, i % 32);
    const float dh = std::abs(h[i] - e[0]);
    EXPECT_LT(std::min(dh, 360.0f - dh), 0.01f) << i;
    EXPECT_NEAR(l[i], e[1], 1e-5) << i;
    EXPECT_NEAR(s[i], e[2], 1e-4) << i;
  }
}

}  // namespace
}  // namespace selfloc::floorcam
