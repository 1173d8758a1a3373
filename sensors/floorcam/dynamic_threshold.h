#pragma once
// The dynamic threshold of paper section 2.2: the floor sample square's statistics, the filter of
// eq. 10, and the per-pixel test of the new image's HSL against them (see floor_analysis_options.h).
#include <opencv2/core.hpp>

#include "engine/vision/moment_image.h"
#include "sensors/floorcam/floor_analysis.h"
#include "sensors/floorcam/floor_analysis_options.h"

namespace selfloc::floorcam {

// The reference lightness over the image: c0 + c1 u + c2 v + c3 u^2 + c4 u v + c5 v^2 with u, v
// scaled to [-1, 1] over the image. A constant (c1..c5 = 0) when not fitted.
struct LightnessSurface {
  double c[6] = {0, 0, 0, 0, 0, 0};
  int width = 1, height = 1;
  double at(double u, double v) const;
};

// Statistics of the sample rectangle of the planes (CV_32F, the image's size) and moments.
FloorSample measureFloorSample(const cv::Mat& h_deg, const cv::Mat& s, const cv::Mat& l, const MomentImage& moments,
                               const cv::Rect& sample, const FloorThresholdOptions& options);

// Eq. 10: fx = (3 - sum_c min(m4_c / moment_max_c, 1)) / 3, per pixel, into `fx` (CV_32F).
void momentFilter(const MomentImage& moments, const FloorSample& sample, cv::Mat& fx);

// The binary test: 255 where L, H and S are within their thresholds of the reference and
// fx >= min_filter, 0 elsewhere. With stride > 1 only every stride-th row and column is written (the
// first pass, which only feeds fitLightness at that stride); the other pixels are left as they were.
void thresholdFloor(const cv::Mat& h_deg, const cv::Mat& s, const cv::Mat& l, const cv::Mat& fx,
                    const FloorSample& sample, const LightnessSurface& reference,
                    const FloorThresholdOptions& options, cv::Mat& mask, int stride = 1);

// Least-squares quadratic surface of L over the pixels of `mask` that are 255, every `stride`-th row
// and column. Returns the constant `fallback` surface when fewer than 64 pixels are free.
LightnessSurface fitLightness(const cv::Mat& l, const cv::Mat& mask, int stride, double fallback);

}  // namespace selfloc::floorcam
