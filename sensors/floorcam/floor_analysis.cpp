#include "sensors/floorcam/floor_analysis.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "engine/error.h"
#include "sensors/floorcam/dynamic_threshold.h"
#include "sensors/floorcam/hsl.h"

namespace selfloc::floorcam {

namespace {

void fail(const std::string& what) { throw InvalidArgument("floor analysis: " + what); }

// Per label of a component image: its pixel count and whether it touches the image border. (OpenCV's
// connectedComponentsWithStats costs ten times the labelling itself; this is one pass.)
void labelAreas(const cv::Mat& labels, int n, std::vector<int>& area, std::vector<std::uint8_t>& border) {
  area.assign(static_cast<std::size_t>(n), 0);
  border.assign(static_cast<std::size_t>(n), 0);
  for (int v = 0; v < labels.rows; ++v) {
    const int* lp = labels.ptr<int>(v);
    for (int u = 0; u < labels.cols; ++u) ++area[static_cast<std::size_t>(lp[u])];
    if (v == 0 || v == labels.rows - 1)
      for (int u = 0; u < labels.cols; ++u) border[static_cast<std::size_t>(lp[u])] = 1;
    border[static_cast<std::size_t>(lp[0])] = 1;
    border[static_cast<std::size_t>(lp[labels.cols - 1])] = 1;
  }
}

// Free blobs smaller than min_area are made obstacles (except the one holding the sample), obstacle
// blobs smaller than min_area that do not touch the border are made free. Leaves in `labels` the free
// components and returns the label of the sample's component (0: none).
int cleanRegions(cv::Mat& mask, const cv::Rect& sample, int min_area, cv::Mat& labels, cv::Mat& obstacles) {
  std::vector<int> area;
  std::vector<std::uint8_t> border;
  // Obstacle holes first, so a filled hole joins its free surroundings.
  if (min_area > 0) {
    cv::compare(mask, 0, obstacles, cv::CMP_EQ);
    const int n = cv::connectedComponents(obstacles, labels, 8, CV_32S);
    labelAreas(labels, n, area, border);
    std::vector<std::uint8_t> fill(static_cast<std::size_t>(n), 0);
    bool any = false;
    for (int i = 1; i < n; ++i) {
      fill[static_cast<std::size_t>(i)] = !border[static_cast<std::size_t>(i)] && area[static_cast<std::size_t>(i)] < min_area;
      any = any || fill[static_cast<std::size_t>(i)];
    }
    if (any)
      for (int v = 0; v < mask.rows; ++v) {
        const int* lp = labels.ptr<int>(v);
        std::uint8_t* mp = mask.ptr<std::uint8_t>(v);
        for (int u = 0; u < mask.cols; ++u)
          if (fill[static_cast<std::size_t>(lp[u])]) mp[u] = 255;
      }
  }
  const int n = cv::connectedComponents(mask, labels, 8, CV_32S);
  // The sample's component: the one with most pixels inside the sample square.
  std::vector<int> in_sample(static_cast<std::size_t>(n), 0);
  for (int v = sample.y; v < sample.y + sample.height; ++v) {
    const int* lp = labels.ptr<int>(v);
    for (int u = sample.x; u < sample.x + sample.width; ++u) ++in_sample[static_cast<std::size_t>(lp[u])];
  }
  int best = 0;
  for (int i = 1; i < n; ++i)
    if (in_sample[static_cast<std::size_t>(i)] > (best ? in_sample[static_cast<std::size_t>(best)] : 0)) best = i;
  if (min_area > 0) {
    labelAreas(labels, n, area, border);
    std::vector<std::uint8_t> drop(static_cast<std::size_t>(n), 0);
    bool any = false;
    for (int i = 1; i < n; ++i)
      if (i != best && area[static_cast<std::size_t>(i)] < min_area) {
        drop[static_cast<std::size_t>(i)] = 1;
        any = true;
      }
    if (any)
      for (int v = 0; v < mask.rows; ++v) {
        int* lp = labels.ptr<int>(v);
        std::uint8_t* mp = mask.ptr<std::uint8_t>(v);
        for (int u = 0; u < mask.cols; ++u)
          if (drop[static_cast<std::size_t>(lp[u])]) {
            mp[u] = 0;
            lp[u] = 0;
          }
      }
  }
  return best;
}

}  // namespace

void FloorThresholdOptions::validate() const {
  auto nonneg = [](double v, const char* name) {
    if (!std::isfinite(v) || v < 0.0) fail(std::string(name) + " must be a finite number >= 0, got " + std::to_string(v));
  };
  nonneg(l_static, "threshold.l_static");
  nonneg(l_dynamic, "threshold.l_dynamic");
  nonneg(h_static_deg, "threshold.h_static_deg");
  nonneg(h_dynamic, "threshold.h_dynamic");
  nonneg(min_saturation_for_hue, "threshold.min_saturation_for_hue");
  nonneg(s_static, "threshold.s_static");
  nonneg(s_dynamic, "threshold.s_dynamic");
  nonneg(min_filter, "threshold.min_filter");
  if (!std::isfinite(moment_gain) || moment_gain <= 0.0)
    fail("threshold.moment_gain must be > 0, got " + std::to_string(moment_gain));
  if (!(moment_percentile >= 0.0 && moment_percentile <= 1.0))
    fail("threshold.moment_percentile must be in [0, 1], got " + std::to_string(moment_percentile));
  if (min_filter > 1.0) fail("threshold.min_filter must be <= 1 (fx lies in [0, 1]), got " + std::to_string(min_filter));
}

void FloorAnalysisOptions::validate() const {
  moments.validate();
  threshold.validate();
  if (sample_size_px < 2) fail("sample_size_px must be >= 2, got " + std::to_string(sample_size_px));
  if (morphology_px < 1 || morphology_px % 2 == 0 || morphology_px > 31)
    fail("morphology_px must be odd and in [1, 31], got " + std::to_string(morphology_px));
  if (min_region_px < 0) fail("min_region_px must be >= 0, got " + std::to_string(min_region_px));
  if (!std::isfinite(polygon_epsilon_px) || polygon_epsilon_px < 0.0)
    fail("polygon_epsilon_px must be >= 0, got " + std::to_string(polygon_epsilon_px));
  if (!std::isfinite(polygon_max_range_m) || polygon_max_range_m <= 0.0)
    fail("polygon_max_range_m must be > 0, got " + std::to_string(polygon_max_range_m));
}

cv::Rect floorSampleRect(int width, int height, int size_px) {
  return cv::Rect(width / 2 - size_px / 2, height - size_px, size_px, size_px);
}

FloorAnalyzer::FloorAnalyzer(const FloorAnalysisOptions& options)
    : options_((options.validate(), options)), kernel_(options.moments) {}

FloorAnalysis FloorAnalyzer::analyze(const cv::Mat& bgr) {
  if (bgr.empty()) fail("empty image");
  if (bgr.type() != CV_8UC3)
    fail("the image must be 8-bit with 3 colour channels, got " + std::to_string(bgr.channels()) + " channel(s) of depth " +
         std::to_string(bgr.depth()));
  if (bgr.cols < options_.sample_size_px || bgr.rows < options_.sample_size_px)
    fail("the image (" + std::to_string(bgr.cols) + " x " + std::to_string(bgr.rows) +
         ") is smaller than the floor sample square (" + std::to_string(options_.sample_size_px) + " px)");
  const auto t0 = std::chrono::steady_clock::now();
  auto lap = [last = t0]() mutable {
    const auto now = std::chrono::steady_clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - last).count();
    last = now;
    return ms;
  };
  FloorAnalysis out;
  const ImageView8 view{bgr.data, bgr.cols, bgr.rows, 3, static_cast<std::ptrdiff_t>(bgr.step[0])};
  // Eq. 9, then the new image (the window means) in HSL.
  if (options_.sparse_moments)
    kernel_.sparse(view, moments_);
  else
    kernel_.dense(view, moments_);
  out.stage_ms.moments = lap();
  h_.create(bgr.rows, bgr.cols, CV_32F);
  s_.create(bgr.rows, bgr.cols, CV_32F);
  l_.create(bgr.rows, bgr.cols, CV_32F);
  bgrToHsl(moments_.mean.data(), static_cast<std::size_t>(bgr.rows) * bgr.cols, h_.ptr<float>(), s_.ptr<float>(),
           l_.ptr<float>());
  const cv::Rect sample_rect = floorSampleRect(bgr.cols, bgr.rows, options_.sample_size_px);
  out.stage_ms.hsl = lap();
  out.sample = measureFloorSample(h_, s_, l_, moments_, sample_rect, options_.threshold);
  momentFilter(moments_, out.sample, fx_);  // eq. 10
  LightnessSurface reference;
  reference.width = bgr.cols;
  reference.height = bgr.rows;
  reference.c[0] = out.sample.l;
  constexpr int kFitStride = 4;  // the first pass and the fit look at every 4th row and column
  const bool fit = options_.threshold.illumination_fit;
  thresholdFloor(h_, s_, l_, fx_, out.sample, reference, options_.threshold, out.mask, fit ? kFitStride : 1);
  if (fit) {
    reference = fitLightness(l_, out.mask, kFitStride, out.sample.l);
    // Anchor the surface at the sample: its value there is what the sample measured.
    const double at_sample = reference.at(sample_rect.x + sample_rect.width / 2.0, sample_rect.y + sample_rect.height / 2.0);
    reference.c[0] += out.sample.l - at_sample;
    thresholdFloor(h_, s_, l_, fx_, out.sample, reference, options_.threshold, out.mask);
  }
  out.stage_ms.threshold = lap();
  // Filtering of the binary image.
  if (options_.morphology_px > 1) {
    const cv::Mat k = cv::getStructuringElement(cv::MORPH_RECT, {options_.morphology_px, options_.morphology_px});
    cv::morphologyEx(out.mask, out.mask, cv::MORPH_OPEN, k);
    cv::morphologyEx(out.mask, out.mask, cv::MORPH_CLOSE, k);
  }
  const int sample_label =
      cleanRegions(out.mask, sample_rect, options_.min_region_px, labels_, region_);
  out.stage_ms.filtering = lap();
  out.free_fraction = static_cast<double>(cv::countNonZero(out.mask)) / static_cast<double>(out.mask.total());
  if (sample_label > 0) {
    cv::compare(labels_, sample_label, region_, cv::CMP_EQ);
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(region_, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    std::size_t best = 0;
    for (std::size_t i = 1; i < contours.size(); ++i)
      if (cv::contourArea(contours[i]) > cv::contourArea(contours[best])) best = i;
    if (!contours.empty()) cv::approxPolyDP(contours[best], out.polygon_px, options_.polygon_epsilon_px, true);
    if (out.polygon_px.size() < 3) out.polygon_px.clear();
  }
  out.stage_ms.polygon = lap();
  out.analyze_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

cv::Mat momentPicture(const MomentImage& m) {
  cv::Mat pic(m.height, m.width, CV_8U);
  // log10(1 + sum of the three moments) over 0 .. 10 (grey levels^4) to 0 .. 255.
  for (int v = 0; v < m.height; ++v) {
    std::uint8_t* p = pic.ptr<std::uint8_t>(v);
    for (int u = 0; u < m.width; ++u) {
      double sum = 0;
      for (int c = 0; c < m.channels; ++c) sum += m.moment4[m.index(u, v, c)];
      p[u] = cv::saturate_cast<std::uint8_t>(25.5 * std::log10(1.0 + sum));
    }
  }
  return pic;
}

cv::Mat maskOverlay(const cv::Mat& bgr, const FloorAnalysis& a) {
  cv::Mat out = bgr.clone();
  cv::Mat green(bgr.size(), CV_8UC3, cv::Scalar(0, 255, 0));
  cv::Mat tinted;
  cv::addWeighted(bgr, 0.6, green, 0.4, 0.0, tinted);
  tinted.copyTo(out, a.mask);
  if (!a.polygon_px.empty())
    cv::polylines(out, std::vector<std::vector<cv::Point>>{a.polygon_px}, true, cv::Scalar(0, 0, 255), 2);
  cv::rectangle(out, floorSampleRect(bgr.cols, bgr.rows), cv::Scalar(255, 0, 0), 1);
  return out;
}

}  // namespace selfloc::floorcam
