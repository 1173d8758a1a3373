#include "sensors/floorcam/square_detection.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "engine/error.h"

namespace selfloc::floorcam {

void SquareDetectionOptions::validate() const {
  if (!(min_area_px > 0.0)) throw InvalidArgument("square detection: min_area_px must be > 0");
  if (!(max_area_fraction > 0.0 && max_area_fraction <= 1.0))
    throw InvalidArgument("square detection: max_area_fraction must be in (0, 1]");
  if (!(min_fill > 0.0 && min_fill <= 1.0)) throw InvalidArgument("square detection: min_fill must be in (0, 1]");
  if (!(min_contrast >= 0.0)) throw InvalidArgument("square detection: min_contrast must be >= 0");
  if (border_margin_px < 0) throw InvalidArgument("square detection: border_margin_px must be >= 0");
  if (!(max_edge_rms_px > 0.0)) throw InvalidArgument("square detection: max_edge_rms_px must be > 0");
}

namespace {

// Bilinear sample of a CV_32F image at (u, v) in CAMERA.md's pixel convention (centres at integers).
float sample(const cv::Mat& g, double u, double v) {
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  const int x1 = std::clamp(x0 + 1, 0, g.cols - 1), y1 = std::clamp(y0 + 1, 0, g.rows - 1);
  const int xa = std::clamp(x0, 0, g.cols - 1), ya = std::clamp(y0, 0, g.rows - 1);
  const float tx = static_cast<float>(u - x0), ty = static_cast<float>(v - y0);
  const float a = g.at<float>(ya, xa), b = g.at<float>(ya, x1), c = g.at<float>(y1, xa), d = g.at<float>(y1, x1);
  return (a + (b - a) * tx) * (1 - ty) + (c + (d - c) * tx) * ty;
}

struct Candidate {
  std::array<Vec2, 4> quad;
  double contrast = 0.0;  // the ranking score
};

// Orders a convex quadrilateral counter-clockwise on the displayed image: with v growing downward,
// that is a negative signed area in (u, v).
std::array<Vec2, 4> displayCounterClockwise(std::array<Vec2, 4> q) {
  double area = 0.0;
  for (int i = 0; i < 4; ++i) area += q[i].x() * q[(i + 1) % 4].y() - q[(i + 1) % 4].x() * q[i].y();
  if (area > 0.0) std::reverse(q.begin(), q.end());
  return q;
}

// The mean grey inside the polygon (ring_px = 0) or in a ring of ring_px around it, computed on the
// polygon's bounding box only.
double meanInside(const cv::Mat& grey, const std::vector<cv::Point>& poly, int ring_px) {
  cv::Rect box = cv::boundingRect(poly);
  box.x -= ring_px + 1;
  box.y -= ring_px + 1;
  box.width += 2 * ring_px + 2;
  box.height += 2 * ring_px + 2;
  box &= cv::Rect(0, 0, grey.cols, grey.rows);
  if (box.empty()) return 0.0;
  std::vector<cv::Point> local;
  for (const auto& p : poly) local.emplace_back(p.x - box.x, p.y - box.y);
  cv::Mat inner(box.size(), CV_8UC1, cv::Scalar(0));
  cv::fillConvexPoly(inner, local, 255);
  cv::Mat mask = inner;
  if (ring_px > 0) {
    cv::Mat outer;
    cv::dilate(inner, outer, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * ring_px + 1, 2 * ring_px + 1)));
    cv::bitwise_xor(outer, inner, mask);
  }
  return cv::mean(grey(box), mask)[0];
}

// Sub-pixel refinement of one side a -> b: edge points along normals, then a robust line through them.
// Returns false when too few profiles show an edge.
bool refineSide(const cv::Mat& g, const Vec2& a, const Vec2& b, const Vec2& centre, cv::Vec4f& line,
                double& rms) {
  const Vec2 e = b - a;
  const double len = e.norm();
  Vec2 n(e.y() / len, -e.x() / len);
  if (n.dot(0.5 * (a + b) - centre) < 0) n = -n;  // outward
  const double half = std::clamp(0.08 * len, 3.0, 8.0), step = 0.25;
  const int count = std::clamp(static_cast<int>(len), 8, 200);
  std::vector<cv::Point2f> pts;
  std::vector<float> prof;
  for (int k = 0; k < count; ++k) {
    const double f = 0.12 + 0.76 * (k + 0.5) / count;
    const Vec2 p = a + f * e;
    prof.clear();
    for (double s = -half; s <= half + 1e-9; s += step) prof.push_back(sample(g, p.x() + s * n.x(), p.y() + s * n.y()));
    const int m = static_cast<int>(prof.size()), q = std::max(2, m / 5);
    double in = 0, out = 0;
    for (int i = 0; i < q; ++i) {
      in += prof[i];
      out += prof[m - 1 - i];
    }
    in /= q;
    out /= q;
    if (in - out < 10.0) continue;
    const double mid = 0.5 * (in + out);
    // The crossing of the mid level nearest the predicted edge (profile centre).
    double best = 1e9;
    for (int i = 0; i + 1 < m; ++i) {
      if ((prof[i] - mid) * (prof[i + 1] - mid) > 0 || prof[i] == prof[i + 1]) continue;
      const double s = -half + step * (i + (prof[i] - mid) / (prof[i] - prof[i + 1]));
      if (std::abs(s) < std::abs(best)) best = s;
    }
    if (std::abs(best) > half) continue;
    pts.emplace_back(static_cast<float>(p.x() + best * n.x()), static_cast<float>(p.y() + best * n.y()));
  }
  if (pts.size() < 6) return false;
  auto distance = [&line](const cv::Point2f& p) { return (p.x - line[2]) * line[1] - (p.y - line[3]) * line[0]; };
  // A robust line, then least squares on its inliers: a dark speck or a grout line of the floor next to
  // the edge moves some edge points, and they must not tilt the side.
  cv::fitLine(pts, line, cv::DIST_HUBER, 0, 0.01, 0.01);
  std::vector<double> ad;
  for (const auto& p : pts) ad.push_back(std::abs(distance(p)));
  std::vector<double> sorted = ad;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double limit = std::max(0.1, 3.0 * 1.4826 * sorted[sorted.size() / 2]);
  std::vector<cv::Point2f> inliers;
  for (std::size_t k = 0; k < pts.size(); ++k)
    if (ad[k] <= limit) inliers.push_back(pts[k]);
  if (inliers.size() < 6) return false;
  cv::fitLine(inliers, line, cv::DIST_L2, 0, 0.01, 0.01);
  double s2 = 0;
  for (const auto& p : inliers) s2 += distance(p) * distance(p);
  rms = std::sqrt(s2 / inliers.size());
  return true;
}

bool intersect(const cv::Vec4f& l1, const cv::Vec4f& l2, Vec2& out) {
  const Vec2 p(l1[2], l1[3]), d(l1[0], l1[1]), q(l2[2], l2[3]), e(l2[0], l2[1]);
  const double den = d.x() * e.y() - d.y() * e.x();
  if (std::abs(den) < 1e-6) return false;
  const double t = ((q - p).x() * e.y() - (q - p).y() * e.x()) / den;
  out = p + t * d;
  return out.allFinite();
}

}  // namespace

std::optional<DetectedSquare> detectSquare(const cv::Mat& image, const SquareDetectionOptions& options,
                                          std::string* why) {
  options.validate();
  auto fail = [why](const std::string& reason) -> std::optional<DetectedSquare> {
    if (why) *why = reason;
    return std::nullopt;
  };
  if (image.empty()) return fail("the image is empty");
  cv::Mat grey8;
  if (image.channels() == 3) cv::cvtColor(image, grey8, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4) cv::cvtColor(image, grey8, cv::COLOR_BGRA2GRAY);
  else grey8 = image;
  if (grey8.depth() != CV_8U) grey8.convertTo(grey8, CV_8U);
  cv::Mat grey;
  grey8.convertTo(grey, CV_32F);
  cv::Mat smooth;
  cv::GaussianBlur(grey8, smooth, cv::Size(5, 5), 0);

  // Thresholds: Otsu's and a ladder through the bright half of the histogram, so that a small square on
  // a textured floor, or under an illumination gradient, still separates at one of them.
  std::vector<double> levels;
  cv::Mat bin;
  levels.push_back(cv::threshold(smooth, bin, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU));
  double lo, hi;
  cv::minMaxLoc(smooth, &lo, &hi);
  for (double f = 0.9; f >= 0.35; f -= 0.05) levels.push_back(lo + f * (hi - lo));

  const double W = image.cols, H = image.rows, max_area = options.max_area_fraction * W * H;
  const double margin = options.border_margin_px;
  std::optional<Candidate> best;
  for (double level : levels) {
    cv::threshold(smooth, bin, level, 255, cv::THRESH_BINARY);
    cv::morphologyEx(bin, bin, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(bin, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    for (const auto& c : contours) {
      const double area = cv::contourArea(c);
      if (area < options.min_area_px || area > max_area) continue;
      std::vector<cv::Point> poly;
      cv::approxPolyDP(c, poly, 0.03 * cv::arcLength(c, true), true);
      if (poly.size() != 4 || !cv::isContourConvex(poly)) continue;
      const double qarea = cv::contourArea(poly);
      if (qarea <= 0 || area / qarea < options.min_fill || qarea / area < options.min_fill) continue;
      bool inside = true;
      for (const auto& p : poly)
        inside = inside && p.x >= margin && p.y >= margin && p.x <= W - 1 - margin && p.y <= H - 1 - margin;
      if (!inside) continue;
      const double in = meanInside(grey, poly, 0);
      const double around = meanInside(grey, poly, 4);
      const double contrast = in - around;
      if (contrast < options.min_contrast) continue;
      // The square is the brightest thing in view: rank by contrast with its surroundings (a floor tile
      // framed by dark grout has some too, but far less; a fragment of the square has bright
      // surroundings).
      const double score = contrast;
      if (!best || score > best->contrast) {
        Candidate cand;
        for (int i = 0; i < 4; ++i) cand.quad[i] = Vec2(poly[i].x, poly[i].y);
        cand.contrast = score;
        best = cand;
      }
    }
  }
  if (!best) return fail("no bright convex quadrilateral wholly inside the image");

  // Two rounds of side refinement: the second starts from the first round's vertices.
  std::array<Vec2, 4> q = displayCounterClockwise(best->quad);
  double worst_rms = 0.0;
  for (int round = 0; round < 2; ++round) {
    Vec2 centre = Vec2::Zero();
    for (const auto& p : q) centre += 0.25 * p;
    std::array<cv::Vec4f, 4> lines;
    worst_rms = 0.0;
    for (int i = 0; i < 4; ++i) {
      double rms = 0;
      if (!refineSide(grey, q[i], q[(i + 1) % 4], centre, lines[i], rms))
        return fail("a side of the bright quadrilateral shows no clear edge");
      worst_rms = std::max(worst_rms, rms);
    }
    std::array<Vec2, 4> r;
    for (int i = 0; i < 4; ++i)
      if (!intersect(lines[(i + 3) % 4], lines[i], r[i]))  // vertex i: sides i-1 and i
        return fail("two sides of the bright quadrilateral are parallel");
    q = r;
  }
  if (worst_rms > options.max_edge_rms_px)
    return fail("the sides of the bright quadrilateral are not straight (edge rms " + std::to_string(worst_rms) + " px)");
  for (const auto& p : q)
    if (p.x() < margin || p.y() < margin || p.x() > W - 1 - margin || p.y() > H - 1 - margin)
      return fail("the square is not wholly inside the image");
  DetectedSquare d;
  d.vertices_px = displayCounterClockwise(q);
  std::vector<cv::Point> poly;
  for (const auto& p : q) poly.emplace_back(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
  d.contrast = meanInside(grey, poly, 0) - meanInside(grey, poly, 4);
  d.edge_rms_px = worst_rms;
  return d;
}

}  // namespace selfloc::floorcam
