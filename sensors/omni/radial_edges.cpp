#include "sensors/omni/radial_edges.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "engine/error.h"
#include "engine/geometry/pose2.h"

namespace selfloc::omni {
namespace {

struct Run {
  int start = 0, end = -1;  // columns, inclusive
  int sign = 0;
  double sum = 0.0;
  int length() const { return end - start + 1; }
};

// Runs of one sign of the azimuthal gradient along one panorama row: samples above `low` of one sign,
// gaps of at most `max_gap` weak samples bridged; `strong` counts the samples above `high` (hysteresis:
// a run is an edge only with enough strong samples, but it extends over the weaker ones).
struct HRun : Run {
  int strong = 0;
  int first_strong = -1;  // the innermost sample above the high threshold
};

void rowRuns(const float* g, const float* high, float low_factor, int n, int max_gap, std::vector<HRun>& runs) {
  runs.clear();
  HRun cur;
  bool open = false;
  for (int i = 0; i < n; ++i) {
    const float v = g[i];
    const int s = v > 0 ? 1 : -1;
    const bool above = std::abs(v) >= low_factor * high[i];
    if (open && (i - cur.end > max_gap + 1 || (above && s != cur.sign))) {
      runs.push_back(cur);
      open = false;
    }
    if (!above) continue;
    if (!open) {
      cur = HRun{};
      cur.start = cur.end = i;
      cur.sign = s;
      open = true;
    }
    cur.end = i;
    cur.sum += std::abs(v);
    if (std::abs(v) >= high[i]) {
      ++cur.strong;
      if (cur.first_strong < 0) cur.first_strong = i;
    }
  }
  if (open) runs.push_back(cur);
}

float sampleBilinear(const cv::Mat& img, double u, double v) {
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= img.cols || y0 + 1 >= img.rows) return -1.0f;
  const float fx = static_cast<float>(u - x0), fy = static_cast<float>(v - y0);
  const std::uint8_t* r0 = img.ptr<std::uint8_t>(y0);
  const std::uint8_t* r1 = img.ptr<std::uint8_t>(y0 + 1);
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}

// Where, along the radial line at `azimuth`, the grey level steps most (the floor meeting a wall), within
// [lo, hi]; averaged over three samples 0.5 px apart across the line. Returns false without a step of
// at least `min_step` grey levels.
bool radialStep(const cv::Mat& grey, const OmniCamera& cam, double azimuth, double lo, double hi,
                double min_step, double& where, double& magnitude) {
  constexpr double kStep = 0.25;
  const int n = static_cast<int>((hi - lo) / kStep) + 5;  // samples lo - 2 step ... hi + 2 step
  std::vector<float> prof(n);
  const double s = std::sin(azimuth), c = std::cos(azimuth);
  for (int k = 0; k < n; ++k) {
    const double rho = lo + (k - 2) * kStep;
    float acc = 0.0f;
    for (int t = -1; t <= 1; ++t) {
      const double u = cam.u0_px + rho * s + 0.5 * t * c, v = cam.v0_px - rho * c + 0.5 * t * s;
      const float g = sampleBilinear(grey, u, v);
      if (g < 0.0f) return false;
      acc += g;
    }
    prof[k] = acc / 3.0f;
  }
  // d[k] = I(rho + 0.5) - I(rho - 0.5) at rho = lo + (k - 2) step.
  int best = -1;
  double best_v = 0.0;
  std::vector<double> d(n, 0.0);
  for (int k = 2; k < n - 2; ++k) {
    d[k] = prof[k + 2] - prof[k - 2];
    if (std::abs(d[k]) > best_v) {
      best_v = std::abs(d[k]);
      best = k;
    }
  }
  if (best < 0 || best_v < min_step) return false;
  double off = 0.0;
  if (best > 2 && best < n - 3) {
    const double a = std::abs(d[best - 1]), b = std::abs(d[best]), e = std::abs(d[best + 1]);
    const double den = a - 2 * b + e;
    if (den < 0.0) off = std::clamp(0.5 * (a - e) / den, -0.5, 0.5);
  }
  where = lo + (best - 2 + off) * kStep;
  magnitude = best_v;
  return true;
}

}  // namespace

void RadialEdgeOptions::validate() const {
  panorama.validate();
  if (!(min_run_px >= 2.0)) throw InvalidArgument("radial edges min_run_px must be >= 2");
  if (!(max_gap_px >= 0.0)) throw InvalidArgument("radial edges max_gap_px must be >= 0");
  if (!(hysteresis > 0.0 && hysteresis <= 1.0)) throw InvalidArgument("radial edges hysteresis must lie in (0, 1]");
  if (!(max_drift_rows > 0.0)) throw InvalidArgument("radial edges max_drift_rows must be > 0");
  if (!(noise_factor > 0.0)) throw InvalidArgument("radial edges noise_factor must be > 0");
  if (!(min_contrast > 0.0)) throw InvalidArgument("radial edges min_contrast must be > 0");
  if (!(suppression_deg > 0.0 && suppression_deg < 10.0))
    throw InvalidArgument("radial edges suppression_deg must lie in (0, 10)");
  if (!(contact_search_px > 0.0)) throw InvalidArgument("radial edges contact_search_px must be > 0");
  if (!(rim_reach_px >= 0.0)) throw InvalidArgument("radial edges rim_reach_px must be >= 0");
  if (!(long_run_px >= min_run_px)) throw InvalidArgument("radial edges long_run_px must be >= min_run_px");
  if (!(blind_margin_px >= 0.0)) throw InvalidArgument("radial edges blind_margin_px must be >= 0");
  if (contact_samples < 2 || contact_samples > 32) throw InvalidArgument("radial edges contact_samples must lie in [2, 32]");
  if (!(contact_first_arc_px >= 0.5)) throw InvalidArgument("radial edges contact_first_arc_px must be >= 0.5");
  if (!(contact_agree_px >= 0.0)) throw InvalidArgument("radial edges contact_agree_px must be >= 0");
}

RadialEdgeDetector::RadialEdgeDetector(const OmniSensor& sensor, const RadialEdgeOptions& options)
    : sensor_(sensor), options_(options) {
  sensor_.validate();
  options_.validate();
  pano_ = makePanorama(sensor_, options_.panorama);
  bands_ = floorBands(sensor_);
  junction_px_ = junctionImageRadius(sensor_);
}

std::optional<RadialEdgeDetector::LineContact> RadialEdgeDetector::floorLineContact(
    const std::vector<std::pair<double, double>>& pts) const {
  // The band of the points (all on one; a point on the band's edge is too near the junction to trust).
  const FloorBand* band = nullptr;
  for (const auto& b : bands_)
    if (pts.front().second > b.rho_min_px && pts.front().second < b.rho_max_px) band = &b;
  if (!band) return std::nullopt;
  std::vector<Vec2> q;
  std::vector<double> slope;  // dD / drho at each point, m per px
  q.reserve(pts.size());
  for (const auto& [da, rho] : pts) {
    if (!(rho > band->rho_min_px && rho < band->rho_max_px)) return std::nullopt;
    const auto D = floorDistance(sensor_, rho);
    const auto D1 = floorDistance(sensor_, std::min(rho + 0.25, band->rho_max_px));
    const auto D0 = floorDistance(sensor_, std::max(rho - 0.25, band->rho_min_px + 1e-6));
    if (!D || !D0 || !D1) return std::nullopt;
    // The floor point in a frame whose x axis is the edge's own ray.
    q.emplace_back(*D * std::cos(da), *D * std::sin(da));
    slope.push_back((*D1 - *D0) / (std::min(rho + 0.25, band->rho_max_px) - std::max(rho - 0.25, band->rho_min_px + 1e-6)));
  }
  // The wall's base: the total least squares line through the floor points.
  Vec2 c = Vec2::Zero();
  for (const Vec2& p : q) c += p;
  c /= static_cast<double>(q.size());
  double sxx = 0, sxy = 0, syy = 0;
  for (const Vec2& p : q) {
    const Vec2 d = p - c;
    sxx += d.x() * d.x();
    sxy += d.x() * d.y();
    syy += d.y() * d.y();
  }
  // The principal direction of the scatter matrix.
  const double ang = 0.5 * std::atan2(2.0 * sxy, sxx - syy);
  const Vec2 n(-std::sin(ang), std::cos(ang));  // the line's normal
  // Where it meets the edge's ray (the positive x axis) and, for the check, every sample's ray.
  if (std::abs(n.x()) < 1e-6) return std::nullopt;
  const double x0 = n.dot(c) / n.x();
  if (!(x0 > 0.0)) return std::nullopt;
  for (std::size_t k = 0; k < q.size(); ++k) {
    const double D = q[k].norm();
    const Vec2 u = q[k] / D;
    const double along = n.dot(c) / n.dot(u);  // the line on this sample's ray
    if (!(slope[k] > 0.0) || std::abs(D - along) / slope[k] > 1.0) return std::nullopt;
  }
  LineContact lc;
  if (x0 < band->floor_min_m || x0 > band->floor_max_m) {
    // The line meets the edge off this part of the mirror: its contact is not imaged here.
    lc.rho_px = x0 < band->floor_min_m ? band->rho_min_px : band->rho_max_px;
    return lc;
  }
  double lo = std::max(band->rho_min_px, 1e-6), hi = band->rho_max_px;
  for (int i = 0; i < 60 && hi - lo > 1e-6; ++i) {
    const double mid = 0.5 * (lo + hi);
    const auto D = floorDistance(sensor_, mid);
    (D && *D < x0 ? lo : hi) = mid;
  }
  lc.rho_px = 0.5 * (lo + hi);
  lc.distance_m = x0;
  return lc;
}

std::vector<RadialEdge> RadialEdgeDetector::detect(const cv::Mat& image) const {
  checkImageSize(sensor_, image.cols, image.rows, "the image");
  cv::Mat grey;
  if (image.type() == CV_8UC3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else if (image.type() == CV_8UC1) {
    grey = image;
  } else {
    throw InvalidArgument("radial edges: the image must be 8-bit BGR or grey");
  }
  cv::Mat pano, sobel, grad;
  unwrapPanorama(pano_, grey, pano);
  // The azimuthal derivative, smoothed along the radius: the column filter of the panorama.
  cv::Sobel(pano, sobel, CV_32F, 0, 1, 3);
  // In grey levels of contrast: a step blurred over ~1.2 px gives 4 C min(1, 2 a / 1.2), a the rows' arc.
  const int rows = pano_.rows(), cols = pano_.radius_count;
  std::vector<float> gain(cols);
  for (int i = 0; i < cols; ++i) {
    const double arc = pano_.radiusOfColumn(i) * pano_.azimuth_step_rad;
    gain[i] = static_cast<float>(1.0 / (4.0 * std::min(1.0, 2.0 * arc / 1.2)));
  }
  grad.create(rows, cols, CV_32F);
  for (int j = 0; j < rows; ++j) {
    const float* in = sobel.ptr<float>(j);
    float* out = grad.ptr<float>(j);
    for (int i = 0; i < cols; ++i) out[i] = in[i] * gain[i];
  }

  // The noise of every column: the median |G| over the azimuths (edges are a small share of them),
  // from every sixth row.
  const int stride = 6;
  const int sampled = (pano_.azimuth_count + stride - 1) / stride;
  std::vector<float> samples(static_cast<std::size_t>(cols) * sampled);
  for (int k = 0; k < sampled; ++k) {
    const float* g = grad.ptr<float>(pano_.pad_rows + k * stride);
    for (int i = 0; i < cols; ++i) samples[static_cast<std::size_t>(i) * sampled + k] = std::abs(g[i]);
  }
  std::vector<float> threshold(cols);
  double sigma_sum = 0.0;
  for (int i = 0; i < cols; ++i) {
    float* c = samples.data() + static_cast<std::size_t>(i) * sampled;
    std::nth_element(c, c + sampled / 2, c + sampled);
    const double sigma = c[sampled / 2] / 0.6745;
    sigma_sum += sigma;
    threshold[i] = static_cast<float>(std::max(options_.min_contrast, options_.noise_factor * sigma));
  }
  const double sigma = sigma_sum / cols;
  const int max_gap = static_cast<int>(std::lround(options_.max_gap_px / pano_.radius_step_px));
  const int min_run = static_cast<int>(std::ceil(options_.min_run_px / pano_.radius_step_px));

  // The best run of every row, extended inward over runs that nearly touch it (a seam, a sign change
  // where the edge's far side changes).
  std::vector<HRun> best(rows);
  std::vector<double> score(rows, 0.0);
  std::vector<HRun> runs;
  for (int j = 0; j < rows; ++j) {
    rowRuns(grad.ptr<float>(j), threshold.data(), static_cast<float>(options_.hysteresis), cols, max_gap, runs);
    int b = -1;
    for (int k = 0; k < static_cast<int>(runs.size()); ++k)
      if (runs[k].strong >= min_run && (b < 0 || runs[k].sum > runs[b].sum)) b = k;
    if (b < 0) continue;
    HRun r = runs[b];
    for (int k = b - 1; k >= 0; --k) {
      if (r.start - runs[k].end > max_gap + 3 || runs[k].length() < 3 || runs[k].first_strong < 0) break;
      r.start = runs[k].start;
      r.first_strong = runs[k].first_strong;
    }
    best[j] = r;
    score[j] = r.sum;
  }

  const int w = std::max(1, static_cast<int>(std::lround(degToRad(options_.suppression_deg) / pano_.azimuth_step_rad)));
  const double min_step = std::max(0.5 * options_.min_contrast, 3.0 * sigma);
  std::vector<RadialEdge> edges;
  for (int j = pano_.pad_rows; j < pano_.pad_rows + pano_.azimuth_count; ++j) {
    if (score[j] <= 0.0) continue;
    bool peak = true;
    for (int k = 1; k <= w && peak; ++k) {
      const int a = std::max(0, j - k), c = std::min(rows - 1, j + k);
      if (score[a] >= score[j] || score[c] > score[j]) peak = false;
    }
    if (!peak) continue;
    const HRun& run = best[j];
    // Walls and pillars stand from the floor up past the mirror's view: their lines reach the rim. A
    // short line that stops inside is a piece of a curve (a nearby wall's base) unless it is long.
    const double outer = pano_.radiusOfColumn(run.end);
    const int last = pano_.last_column[j] >= 0 ? pano_.last_column[j] : cols - 1;
    if (outer < pano_.radiusOfColumn(last) - options_.rim_reach_px && run.length() * pano_.radius_step_px < options_.long_run_px)
      continue;

    // Fit the line: the sub-row peak of |G| at every radius of the run, averaged (robustly).
    std::vector<std::pair<double, double>> rows_w;  // (row, weight)
    std::vector<int> cols_of;
    for (int i = run.start; i <= run.end; ++i) {
      int rm = -1;
      double vm = 0.0;
      for (int r = j - 2; r <= j + 2; ++r) {
        if (r < 1 || r >= rows - 1) continue;
        const double v = run.sign * grad.at<float>(r, i);
        if (v > vm) {
          vm = v;
          rm = r;
        }
      }
      if (rm < 0 || vm < options_.hysteresis * threshold[i]) continue;
      const double a = std::max(0.0, run.sign * static_cast<double>(grad.at<float>(rm - 1, i)));
      const double c = std::max(0.0, run.sign * static_cast<double>(grad.at<float>(rm + 1, i)));
      const double den = a - 2 * vm + c;
      const double off = den < 0.0 ? std::clamp(0.5 * (a - c) / den, -0.5, 0.5) : 0.0;
      rows_w.emplace_back(rm + off, vm);
      cols_of.push_back(i);
    }
    if (rows_w.size() < 3) continue;
    std::vector<std::pair<double, double>> sorted = rows_w;
    std::sort(sorted.begin(), sorted.end());
    double half = 0.0, wsum = 0.0;
    for (const auto& p : sorted) half += p.second;
    double med = sorted.front().first;
    for (const auto& p : sorted) {
      wsum += p.second;
      if (wsum >= 0.5 * half) {
        med = p.first;
        break;
      }
    }
    // A radial line keeps its row; a slanted line (the base of a nearby wall) drifts across rows.
    double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (std::size_t k = 0; k < rows_w.size(); ++k) {
      if (std::abs(rows_w[k].first - med) > 1.5) continue;
      const double wgt = rows_w[k].second, x = cols_of[k], y = rows_w[k].first;
      sw += wgt;
      sx += wgt * x;
      sy += wgt * y;
      sxx += wgt * x * x;
      sxy += wgt * x * y;
    }
    const double var = sxx * sw - sx * sx;
    const double slope = var > 1e-12 ? (sxy * sw - sx * sy) / var : 0.0;
    if (std::abs(slope) * (run.end - run.start + 1) > options_.max_drift_rows) continue;
    double num = 0.0, den = 0.0;
    for (const auto& p : rows_w)
      if (std::abs(p.first - med) <= 0.75) {
        num += p.first * p.second;
        den += p.second;
      }
    const double row = num / den;

    RadialEdge e;
    e.azimuth_rad = pano_.azimuthOfRow(row);
    e.sign = run.sign;
    e.outer_rho_px = pano_.radiusOfColumn(run.end);
    const double mean_g = run.sum / run.length();
    e.strength = mean_g * std::sqrt(run.length() * pano_.radius_step_px / 10.0);

    // The floor contact: where the floor meets the walls on either side of the line, extrapolated to the
    // line itself; the nearest of the two sides (a far side seen past an occluding edge meets the floor
    // further out), or both when they agree.
    const double coarse = pano_.radiusOfColumn(run.first_strong);
    const double S = options_.contact_search_px;
    struct Side {
      double rho = 0.0;
      bool floor_line = false;         // from the floor line (then `distance` is the contact's, nullopt when
      std::optional<double> distance;  // the line meets the ray off the band: not imaged)
    };
    std::vector<Side> sides;
    for (int side = -1; side <= 1; side += 2) {
      std::vector<std::pair<double, double>> pts;  // (azimuth offset, boundary radius)
      // Follow the floor/wall boundary away from the line: it may run inward or outward steeply.
      double lo_w = coarse - S - 2.0, hi_w = coarse + S;
      for (int k = 0; k < options_.contact_samples; ++k) {
        const double arc = options_.contact_first_arc_px + k;
        const double da = side * arc / std::max(coarse, 4.0);
        if (pts.size() >= 2) {
          const auto& p1 = pts[pts.size() - 2];
          const auto& p2 = pts.back();
          const double expect = p2.second + (p2.second - p1.second) / (p2.first - p1.first) * (da - p2.first);
          lo_w = expect - 1.5;
          hi_w = expect + 1.5;
        } else if (pts.size() == 1) {
          lo_w = pts.back().second - 2.5;
          hi_w = pts.back().second + 2.5;
        }
        double where = 0.0, mag = 0.0;
        if (!radialStep(grey, sensor_.camera, e.azimuth_rad + da, lo_w, hi_w, min_step, where, mag)) continue;
        pts.emplace_back(da, where);
      }
      if (pts.size() < 2) continue;
      if (const auto c = floorLineContact(pts)) {
        if (c->rho_px >= coarse - S - 2.0 && c->rho_px <= coarse + 2.0 * S)
          sides.push_back({c->rho_px, true, c->distance_m});
        continue;
      }
      // Points off the floor bands (the multipart's junction): a straight line in the image instead.
      double sx = 0, sy = 0, sxx = 0, sxy = 0;
      const double m = static_cast<double>(pts.size());
      for (const auto& p : pts) {
        sx += p.first;
        sy += p.second;
        sxx += p.first * p.first;
        sxy += p.first * p.second;
      }
      const double det = m * sxx - sx * sx;
      if (std::abs(det) < 1e-18) continue;
      const double slope = (m * sxy - sx * sy) / det;
      const double icpt = (sy - slope * sx) / m;
      double worst = 0.0;
      for (const auto& p : pts) worst = std::max(worst, std::abs(p.second - (icpt + slope * p.first)));
      if (worst > 1.0 || icpt < coarse - S - 2.0 || icpt > coarse + 2.0 * S) continue;
      sides.push_back({icpt, false, std::nullopt});
    }
    Side chosen{coarse, false, std::nullopt};
    if (!sides.empty()) {
      std::sort(sides.begin(), sides.end(), [](const Side& a, const Side& b) { return a.rho < b.rho; });
      chosen = sides[0];
      // Both sides of a corner meet the floor at the same point: average them.
      if (sides.size() == 2 && sides[1].rho - sides[0].rho <= options_.contact_agree_px &&
          sides[0].floor_line == sides[1].floor_line && sides[0].distance.has_value() == sides[1].distance.has_value()) {
        chosen.rho = 0.5 * (sides[0].rho + sides[1].rho);
        if (chosen.distance) chosen.distance = 0.5 * (*sides[0].distance + *sides[1].distance);
      }
    }
    e.contact_rho_px = chosen.rho;
    const bool at_junction = junction_px_ && std::abs(chosen.rho - *junction_px_) <= options_.blind_margin_px;
    if (chosen.floor_line) {
      if (!at_junction) e.distance_m = chosen.distance;
    } else {
      bool in_band = false;
      for (const auto& b : bands_)
        if (chosen.rho >= b.rho_min_px && chosen.rho <= b.rho_max_px) in_band = true;
      if (!at_junction && in_band) e.distance_m = floorDistance(sensor_, chosen.rho);
    }
    edges.push_back(e);
  }
  std::sort(edges.begin(), edges.end(), [](const RadialEdge& a, const RadialEdge& b) { return a.azimuth_rad < b.azimuth_rad; });
  return edges;
}

}  // namespace selfloc::omni
