#pragma once
// HSL (hue, saturation, lightness) of colours given as B, G, R grey levels in [0, 255] (OpenCV
// channel order), the colour space in which paper section 2.2 thresholds the new image.
//   L = (max + min) / 2,  S = (max - min) / (1 - |2 L - 1|)  (0 for grey),  H in [0, 360) degrees
//   (0 for grey), with max, min over R, G, B scaled to [0, 1]: the usual definition (as OpenCV's HLS).
#include <cstddef>

namespace selfloc::floorcam {

struct Hsl {
  float h_deg;
  float s;
  float l;
};

Hsl hslFromBgr(float b, float g, float r);

// n interleaved B, G, R triples -> planes h, s, l.
void bgrToHsl(const float* bgr, std::size_t n, float* h_deg, float* s, float* l);

}  // namespace selfloc::floorcam
