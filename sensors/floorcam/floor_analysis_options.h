#pragma once
// The knobs of the floor camera's image analysis (paper section 2.2) in one place: the moment image,
// the static and dynamic parts of the threshold, the filtering of the binary image and the polygon.
// The lead wires this struct into the project's YAML configuration.
//
// How the threshold works (section 2.2, eq. 10). The "new image" is the window mean of each colour
// channel (eq. 9): it removes the floor's fine texture, and the 4th moments tell where the texture
// changes. It is converted to HSL. The floor sample square (CAMERA.md: 64 x 64 pixels at the bottom
// centre) gives the floor's reference lightness, hue and saturation and their spread. A pixel is free
// floor when its L, H and S are each within a threshold of the reference:
//   threshold(x, y) = static + dynamic * spread * fx(x, y)
// where fx is the filter of eq. 10, (3 - sum over R, G, B of moment(x, y) / moment_max) / 3, with each
// ratio clipped to 1 so fx lies in [0, 1]: 1 on uniform floor, 0 where the moments are high (an
// obstacle's edge). moment_max per channel is moment_gain times a high percentile of that channel's
// moment in the floor sample, so a floor's own texture keeps fx high and only a change of texture
// lowers it. Where fx falls below min_filter the pixel is an obstacle whatever its colour.
//
// An illumination gradient changes L slowly across the image; the reference L is therefore a
// quadratic surface in (u, v) fitted to the pixels a first pass found free (illumination_fit), not
// the sample's value alone.
#include <string>

#include "engine/vision/moment_image.h"

namespace selfloc::floorcam {

struct FloorThresholdOptions {
  // Lightness, HSL L in [0, 1].
  double l_static = 0.07;
  double l_dynamic = 3.0;      // times the sample's robust spread of L (1.4826 MAD)
  // Hue, degrees; tested only where both the pixel and the floor are saturated enough to have one.
  double h_static_deg = 10.0;
  double h_dynamic = 3.0;      // times the sample's robust circular spread of H
  double min_saturation_for_hue = 0.10;
  // Saturation, HSL S in [0, 1].
  double s_static = 0.05;
  double s_dynamic = 3.0;
  // Eq. 10.
  double moment_gain = 6.0;        // moment_max = moment_gain * the sample's moment_percentile
  double moment_percentile = 0.95;
  double min_filter = 0.15;        // fx below this: an obstacle (a sharp change of texture)
  bool illumination_fit = true;    // quadratic L surface from a first pass (see above)
  void validate() const;
};

struct FloorAnalysisOptions {
  MomentImageOptions moments;          // window 7 x 7, sparse grid every 4 px
  bool sparse_moments = true;          // the paper's saving; false: every pixel
  FloorThresholdOptions threshold;
  int sample_size_px = 64;             // the floor sample square's side (CAMERA.md: 64)
  // Filtering of the binary image: an opening then a closing with a square of this side (odd, 1 = none),
  // then free blobs and obstacle holes smaller than min_region_px pixels are removed.
  int morphology_px = 5;
  int min_region_px = 400;
  double polygon_epsilon_px = 2.0;     // CAMERA.md: simplified by at most 2 px
  double polygon_max_range_m = 10.0;   // CAMERA.md: rays clipped to 10 m
  // Throws InvalidArgument naming the option.
  void validate() const;
};

}  // namespace selfloc::floorcam
