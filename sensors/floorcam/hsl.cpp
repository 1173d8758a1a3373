#include "sensors/floorcam/hsl.h"

#include <algorithm>
#include <cmath>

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

void bgrToHsl(const float* bgr, std::size_t n, float* h_deg, float* s, float* l) {
  for (std::size_t i = 0; i < n; ++i) {
    const Hsl c = hslFromBgr(bgr[3 * i], bgr[3 * i + 1], bgr[3 * i + 2]);
    h_deg[i] = c.h_deg;
    s[i] = c.s;
    l[i] = c.l;
  }
}

}  // namespace selfloc::floorcam
