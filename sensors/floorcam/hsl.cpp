#include "sensors/floorcam/hsl.h"

#include <algorithm>
#include <cmath>

#include "engine/vision/vector_clones.h"

namespace selfloc::floorcam {

Hsl hslFromBgr(float b, float g, float r) {
  constexpr float k = 1.0f / 255.0f;
  b = std::clamp(b * k, 0.0f, 1.0f);
  g = std::clamp(g * k, 0.0f, 1.0f);
  r = std::clamp(r * k, 0.0f, 1.0f);
  const float mx = std::max(r, std::max(g, b)), mn = std::min(r, std::min(g, b));
  const float l = 0.5f * (mx + mn), d = mx - mn;
  if (d <= 1e-6f) return {0.0f, 0.0f, l};
  const float s = d / std::max(1e-6f, 1.0f - std::abs(2.0f * l - 1.0f));
  float h;
  if (mx == r)
    h = 60.0f * (g - b) / d;
  else if (mx == g)
    h = 60.0f * (b - r) / d + 120.0f;
  else
    h = 60.0f * (r - g) / d + 240.0f;
  if (h < 0.0f) h += 360.0f;
  if (h >= 360.0f) h -= 360.0f;
  return {h, std::min(s, 1.0f), l};
}

SELFLOC_VECTOR_CLONES
void bgrToHsl(const float* bgr, std::size_t n, float* h_deg, float* s, float* l) {
  // Branch-free form of hslFromBgr (so the loop vectorizes); the same formulas.
  constexpr float k = 1.0f / 255.0f;
  for (std::size_t i = 0; i < n; ++i) {
    const float b = std::clamp(bgr[3 * i] * k, 0.0f, 1.0f), g = std::clamp(bgr[3 * i + 1] * k, 0.0f, 1.0f),
                r = std::clamp(bgr[3 * i + 2] * k, 0.0f, 1.0f);
    const float mx = std::max(r, std::max(g, b)), mn = std::min(r, std::min(g, b));
    const float ll = 0.5f * (mx + mn), d = mx - mn;
    const bool grey = d <= 1e-6f;
    const float dd = grey ? 1.0f : d;
    const float ss = std::min(d / std::max(1e-6f, 1.0f - std::abs(2.0f * ll - 1.0f)), 1.0f);
    float hh = mx == r ? 60.0f * (g - b) / dd : (mx == g ? 60.0f * (b - r) / dd + 120.0f : 60.0f * (r - g) / dd + 240.0f);
    hh = hh < 0.0f ? hh + 360.0f : hh;
    hh = hh >= 360.0f ? hh - 360.0f : hh;
    h_deg[i] = grey ? 0.0f : hh;
    s[i] = grey ? 0.0f : ss;
    l[i] = ll;
  }
}

}  // namespace selfloc::floorcam
