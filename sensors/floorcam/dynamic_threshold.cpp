#include "sensors/floorcam/dynamic_threshold.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

#include "engine/vision/vector_clones.h"

namespace selfloc::floorcam {

namespace {

constexpr double kMadToSigma = 1.4826;

double median(std::vector<float>& v) {
  if (v.empty()) return 0.0;
  auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

double percentile(std::vector<float>& v, double p) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::ptrdiff_t>(std::clamp(p, 0.0, 1.0) * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[static_cast<std::size_t>(k)];
}

// Robust spread: 1.4826 times the median absolute deviation from `centre`.
double spread(const std::vector<float>& v, double centre) {
  std::vector<float> d(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) d[i] = static_cast<float>(std::abs(v[i] - centre));
  return kMadToSigma * median(d);
}

float hueDistance(float a, float b) {
  const float d = std::abs(a - b);
  return std::min(d, 360.0f - d);
}

}  // namespace

double LightnessSurface::at(double u, double v) const {
  const double x = 2.0 * u / std::max(1, width - 1) - 1.0, y = 2.0 * v / std::max(1, height - 1) - 1.0;
  return c[0] + c[1] * x + c[2] * y + c[3] * x * x + c[4] * x * y + c[5] * y * y;
}

FloorSample measureFloorSample(const cv::Mat& h_deg, const cv::Mat& s, const cv::Mat& l, const MomentImage& moments,
                               const cv::Rect& rect, const FloorThresholdOptions& options) {
  std::vector<float> hv, sv, lv, mv[3];
  const std::size_t n = static_cast<std::size_t>(rect.area());
  hv.reserve(n);
  sv.reserve(n);
  lv.reserve(n);
  double sin_sum = 0, cos_sum = 0;
  for (int v = rect.y; v < rect.y + rect.height; ++v)
    for (int u = rect.x; u < rect.x + rect.width; ++u) {
      const float hh = h_deg.at<float>(v, u), ss = s.at<float>(v, u);
      hv.push_back(hh);
      sv.push_back(ss);
      lv.push_back(l.at<float>(v, u));
      sin_sum += ss * std::sin(hh * CV_PI / 180.0);
      cos_sum += ss * std::cos(hh * CV_PI / 180.0);
      for (int c = 0; c < 3; ++c) mv[c].push_back(moments.moment4[moments.index(u, v, c)]);
    }
  FloorSample f;
  f.l = median(lv);
  f.s = median(sv);
  f.l_spread = spread(lv, f.l);
  f.s_spread = spread(sv, f.s);
  f.has_hue = f.s >= options.min_saturation_for_hue;
  double h = std::atan2(sin_sum, cos_sum) * 180.0 / CV_PI;
  if (h < 0) h += 360.0;
  f.h_deg = h;
  std::vector<float> dh;
  for (std::size_t i = 0; i < hv.size(); ++i)
    if (sv[i] >= options.min_saturation_for_hue) dh.push_back(hueDistance(hv[i], static_cast<float>(h)));
  f.h_spread_deg = dh.empty() ? 0.0 : kMadToSigma * median(dh);
  for (int c = 0; c < 3; ++c)
    // A floor with no texture at all still has sensor noise; 1 grey level^4 keeps the ratio finite.
    f.moment_max[c] = std::max(1.0, options.moment_gain * percentile(mv[c], options.moment_percentile));
  return f;
}

SELFLOC_VECTOR_CLONES
void momentFilter(const MomentImage& moments, const FloorSample& sample, cv::Mat& fx) {
  fx.create(moments.height, moments.width, CV_32F);
  const float k0 = static_cast<float>(1.0 / sample.moment_max[0]), k1 = static_cast<float>(1.0 / sample.moment_max[1]),
              k2 = static_cast<float>(1.0 / sample.moment_max[2]);
  const float* m = moments.moment4.data();
  const int width = moments.width;
  for (int v = 0; v < moments.height; ++v) {
    float* out = fx.ptr<float>(v);
    const float* row = m + static_cast<std::size_t>(v) * width * 3;
    for (int u = 0; u < width; ++u) {
      const float r = std::min(row[3 * u] * k0, 1.0f) + std::min(row[3 * u + 1] * k1, 1.0f) +
                      std::min(row[3 * u + 2] * k2, 1.0f);
      out[u] = (3.0f - r) * (1.0f / 3.0f);  // eq. 10
    }
  }
}

SELFLOC_VECTOR_CLONES
void thresholdFloor(const cv::Mat& h_deg, const cv::Mat& s, const cv::Mat& l, const cv::Mat& fx,
                    const FloorSample& sample, const LightnessSurface& reference,
                    const FloorThresholdOptions& o, cv::Mat& mask, int stride) {
  mask.create(l.rows, l.cols, CV_8U);
  const int step = std::max(1, stride);
  const float l_st = static_cast<float>(o.l_static), l_dy = static_cast<float>(o.l_dynamic * sample.l_spread);
  const float s_st = static_cast<float>(o.s_static), s_dy = static_cast<float>(o.s_dynamic * sample.s_spread);
  const float h_st = static_cast<float>(o.h_static_deg), h_dy = static_cast<float>(o.h_dynamic * sample.h_spread_deg);
  const float s_ref = static_cast<float>(sample.s), h_ref = static_cast<float>(sample.h_deg);
  const float min_sat = sample.has_hue ? static_cast<float>(o.min_saturation_for_hue) : 2.0f;  // 2: never
  const float min_fx = static_cast<float>(o.min_filter);
  const float xs = 2.0f / static_cast<float>(std::max(1, l.cols - 1));
  const int cols = l.cols;
  for (int v = 0; v < l.rows; v += step) {
    const float *lp = l.ptr<float>(v), *sp = s.ptr<float>(v), *hp = h_deg.ptr<float>(v), *fp = fx.ptr<float>(v);
    std::uint8_t* out = mask.ptr<std::uint8_t>(v);
    // The reference lightness along the row is a quadratic in x = 2 u / (W - 1) - 1.
    const double y = 2.0 * v / std::max(1, l.rows - 1) - 1.0;
    const auto& c = reference.c;
    const float a0 = static_cast<float>(c[0] + c[2] * y + c[5] * y * y), a1 = static_cast<float>(c[1] + c[4] * y),
                a2 = static_cast<float>(c[3]);
    auto test = [&](int u) -> std::uint8_t {
      const float f = fp[u];
      const float x = static_cast<float>(u) * xs - 1.0f;
      const float l_ref = a0 + x * (a1 + x * a2);
      const float dh0 = std::abs(hp[u] - h_ref), dh = std::min(dh0, 360.0f - dh0);
      // Bitwise on 0/1 integers rather than && and ||: no branch per pixel, so the loop vectorizes.
      const unsigned ok = unsigned{f >= min_fx} & unsigned{std::abs(lp[u] - l_ref) <= l_st + l_dy * f} &
                          unsigned{std::abs(sp[u] - s_ref) <= s_st + s_dy * f} &
                          (unsigned{sp[u] < min_sat} | unsigned{dh <= h_st + h_dy * f});
      return static_cast<std::uint8_t>(ok ? 255 : 0);
    };
    if (step == 1)  // a unit stride and a known count (cols, not l.cols: out may alias it): vectorizes
      for (int u = 0; u < cols; ++u) out[u] = test(u);
    else
      for (int u = 0; u < cols; u += step) out[u] = test(u);
  }
}

LightnessSurface fitLightness(const cv::Mat& l, const cv::Mat& mask, int stride, double fallback) {
  LightnessSurface surf;
  surf.width = l.cols;
  surf.height = l.rows;
  surf.c[0] = fallback;
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  std::size_t n = 0;
  for (int v = 0; v < l.rows; v += stride) {
    const float* lp = l.ptr<float>(v);
    const std::uint8_t* mp = mask.ptr<std::uint8_t>(v);
    const double y = 2.0 * v / std::max(1, l.rows - 1) - 1.0;
    for (int u = 0; u < l.cols; u += stride) {
      if (!mp[u]) continue;
      const double x = 2.0 * u / std::max(1, l.cols - 1) - 1.0;
      // A += phi phi^T (lower triangle) and b += phi l, written out: the products and the order of the
      // sums are those of Eigen's rankUpdate, without its per-call overhead.
      const double phi[6] = {1.0, x, y, x * x, x * y, y * y};
      for (int j = 0; j < 6; ++j)
        for (int i = j; i < 6; ++i) A(i, j) += phi[j] * phi[i];
      for (int i = 0; i < 6; ++i) b(i) += phi[i] * lp[u];
      ++n;
    }
  }
  if (n < 64) return surf;
  A.triangularView<Eigen::StrictlyUpper>() = A.transpose();
  // A little ridge keeps the surface flat where the free pixels do not constrain it (one corner only).
  A.diagonal().tail<5>().array() += 1e-3 * static_cast<double>(n);
  const Eigen::Matrix<double, 6, 1> c = A.ldlt().solve(b);
  if (!c.allFinite()) return surf;
  for (int i = 0; i < 6; ++i) surf.c[i] = c[i];
  return surf;
}

}  // namespace selfloc::floorcam
