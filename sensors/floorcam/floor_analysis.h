#pragma once
// The floor camera's image analysis (paper section 2.2; CAMERA.md section 1, `floorcam analyze`):
// moment image (eq. 9) -> new image -> HSL -> dynamic threshold with the filter of eq. 10 -> filtered
// binary mask of the free floor -> the outer boundary of the free region that holds the floor sample
// square. See floor_analysis_options.h for how the threshold is built.
#include <opencv2/core.hpp>
#include <vector>

#include "engine/vision/moment_image.h"
#include "sensors/floorcam/floor_analysis_options.h"

namespace selfloc::floorcam {

// What the floor sample square says about the floor (the dynamic part of the threshold).
struct FloorSample {
  double l = 0, s = 0, h_deg = 0;              // reference lightness, saturation, hue
  double l_spread = 0, s_spread = 0, h_spread_deg = 0;  // robust spreads (1.4826 MAD)
  bool has_hue = false;                        // saturated enough for the hue test
  double moment_max[3] = {0, 0, 0};            // eq. 10's moment_max per channel (B, G, R order)
};

struct FloorAnalysis {
  cv::Mat mask;                          // CV_8UC1, the image's size: 255 free floor, 0 anything else
  double free_fraction = 0.0;            // share of mask pixels that are 255
  // The outer boundary (holes ignored) of the free region holding the floor sample square, simplified
  // by polygon_epsilon_px, in pixel coordinates (CAMERA.md convention); empty when the sample square
  // holds no free pixel.
  std::vector<cv::Point> polygon_px;
  FloorSample sample;
  double analyze_ms = 0.0;               // wall time of analyze(): moments, HSL, threshold, polygon
  struct {
    double moments = 0, hsl = 0, threshold = 0, filtering = 0, polygon = 0;
  } stage_ms;                            // its parts
};

// Holds the moment kernel and the per-frame buffers: after the first frame of a size, analyzing a frame
// allocates little (OpenCV's contour and component outputs aside).
class FloorAnalyzer {
 public:
  // Throws InvalidArgument when options.validate() does.
  explicit FloorAnalyzer(const FloorAnalysisOptions& options = {});

  // `bgr`: CV_8UC3 (OpenCV channel order). Throws InvalidArgument when it is empty, not 8-bit with 3
  // channels, or smaller than the floor sample square.
  FloorAnalysis analyze(const cv::Mat& bgr);

  // The moment image of the last analyze().
  const MomentImage& moments() const { return moments_; }
  const FloorAnalysisOptions& options() const { return options_; }
  int threads() const { return kernel_.threads(); }

 private:
  FloorAnalysisOptions options_;
  MomentKernel kernel_;
  MomentImage moments_;
  cv::Mat l_, s_, h_, fx_;  // CV_32F planes of the new image in HSL and the filter of eq. 10
  cv::Mat labels_, region_, stats_, centroids_;  // the filtering's scratch, reused
};

// The floor sample square of a W x H image (CAMERA.md): columns W/2 - size/2 ... W/2 + size/2 - 1 and
// rows H - size ... H - 1.
cv::Rect floorSampleRect(int width, int height, int size_px = 64);

// Pictures for people: the moment image (sum over channels of the 4th moment, log scale, as grey) and
// the frame with the free floor tinted green and the polygon drawn in red.
cv::Mat momentPicture(const MomentImage& moments);
cv::Mat maskOverlay(const cv::Mat& bgr, const FloorAnalysis& analysis);

}  // namespace selfloc::floorcam
