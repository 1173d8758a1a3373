#include "robot/coop/coop_plot.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "engine/error.h"

namespace selfloc::coop {

namespace {

cv::Scalar scalar(const Bgr& c) { return {double(c[0]), double(c[1]), double(c[2])}; }

std::string encodePng(const cv::Mat& img) {
  std::vector<unsigned char> buf;
  if (!cv::imencode(".png", img, buf)) throw IoError("could not encode the PNG picture");
  return {buf.begin(), buf.end()};
}

}  // namespace

std::string hallPng(const std::vector<Segment>& walls, const std::vector<Vec2>& landmarks,
                    const std::vector<PlotTrack>& tracks, const std::vector<PlotEllipse>& ellipses, double px_per_m) {
  Vec2 lo(1e300, 1e300), hi(-1e300, -1e300);
  auto grow = [&](const Vec2& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  };
  for (const auto& w : walls) grow(w.a), grow(w.b);
  for (const auto& l : landmarks) grow(l);
  for (const auto& t : tracks)
    for (const auto& p : t.points) grow(p);
  if (lo.x() > hi.x()) lo = hi = Vec2::Zero();
  lo -= Vec2(1, 1);
  hi += Vec2(1, 1);
  const int W = std::clamp(static_cast<int>((hi.x() - lo.x()) * px_per_m), 50, 4000);
  const int H = std::clamp(static_cast<int>((hi.y() - lo.y()) * px_per_m), 50, 4000);
  const double s = std::min(W / (hi.x() - lo.x()), H / (hi.y() - lo.y()));
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](const Vec2& p) { return cv::Point2d((p.x() - lo.x()) * s, H - 1 - (p.y() - lo.y()) * s); };
  const int shift = 4;  // sub-pixel drawing
  auto fx = [&](const Vec2& p) {
    const cv::Point2d q = px(p);
    return cv::Point(static_cast<int>(std::lround(q.x * (1 << shift))), static_cast<int>(std::lround(q.y * (1 << shift))));
  };
  for (const auto& w : walls) cv::line(img, fx(w.a), fx(w.b), cv::Scalar(90, 90, 90), 3, cv::LINE_AA, shift);
  for (const auto& l : landmarks) cv::drawMarker(img, px(l), cv::Scalar(0, 0, 0), cv::MARKER_CROSS, 10, 2);
  for (const auto& t : tracks)
    for (std::size_t k = 1; k < t.points.size(); ++k)
      cv::line(img, fx(t.points[k - 1]), fx(t.points[k]), scalar(t.color), t.thickness, cv::LINE_AA, shift);
  for (const auto& e : ellipses) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(e.covariance);
    const Eigen::Vector2d ev = eig.eigenvalues().cwiseMax(0.0);
    const Eigen::Vector2d major = eig.eigenvectors().col(1);
    const double angle_deg = -std::atan2(major.y(), major.x()) * 180.0 / M_PI;  // image y points down
    const cv::Size2d axes(std::max(1.0, 2.0 * std::sqrt(ev(1)) * s), std::max(1.0, 2.0 * std::sqrt(ev(0)) * s));
    cv::ellipse(img, cv::RotatedRect(cv::Point2f(px(e.center)), cv::Size2f(2 * axes.width, 2 * axes.height),
                                     static_cast<float>(angle_deg)),
                scalar(e.color), 2, cv::LINE_AA);
    cv::circle(img, px(e.center), 3, scalar(e.color), cv::FILLED, cv::LINE_AA);
  }
  return encodePng(img);
}

std::string logLogPng(const std::string& title, const std::string& y_label, const std::vector<double>& n,
                      const std::vector<PlotSeries>& series) {
  const int W = 800, H = 560, left = 90, right = 30, top = 50, bottom = 70;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  double xlo = 1e300, xhi = -1e300, ylo = 1e300, yhi = -1e300;
  for (const double v : n) xlo = std::min(xlo, v), xhi = std::max(xhi, v);
  for (const auto& s : series)
    for (const double v : s.y)
      if (v > 0) ylo = std::min(ylo, v), yhi = std::max(yhi, v);
  if (!(xlo > 0) || !(ylo > 0) || xlo >= xhi) throw InvalidArgument("logLogPng: need positive, distinct values");
  const double lx0 = std::floor(std::log10(xlo)), lx1 = std::ceil(std::log10(xhi));
  const double ly0 = std::floor(std::log10(ylo)), ly1 = std::max(ly0 + 1, std::ceil(std::log10(yhi)));
  auto px = [&](double x, double y) {
    return cv::Point(static_cast<int>(left + (std::log10(x) - lx0) / (lx1 - lx0) * (W - left - right)),
                     static_cast<int>(H - bottom - (std::log10(y) - ly0) / (ly1 - ly0) * (H - top - bottom)));
  };
  const cv::Scalar grid(220, 220, 220), ink(0, 0, 0);
  for (double e = lx0; e <= lx1; ++e) {
    const double x = std::pow(10.0, e);
    cv::line(img, px(x, std::pow(10.0, ly0)), px(x, std::pow(10.0, ly1)), grid, 1);
    cv::putText(img, cv::format("%g", x), px(x, std::pow(10.0, ly0)) + cv::Point(-12, 22), cv::FONT_HERSHEY_SIMPLEX, 0.5, ink, 1, cv::LINE_AA);
  }
  for (double e = ly0; e <= ly1; ++e) {
    const double y = std::pow(10.0, e);
    cv::line(img, px(std::pow(10.0, lx0), y), px(std::pow(10.0, lx1), y), grid, 1);
    cv::putText(img, cv::format("%g", y), px(std::pow(10.0, lx0), y) + cv::Point(-70, 5), cv::FONT_HERSHEY_SIMPLEX, 0.45, ink, 1, cv::LINE_AA);
  }
  cv::rectangle(img, cv::Point(left, top), cv::Point(W - right, H - bottom), ink, 1);
  cv::putText(img, title, cv::Point(left, 30), cv::FONT_HERSHEY_SIMPLEX, 0.6, ink, 1, cv::LINE_AA);
  cv::putText(img, "robots n", cv::Point(W / 2 - 30, H - 20), cv::FONT_HERSHEY_SIMPLEX, 0.55, ink, 1, cv::LINE_AA);
  cv::putText(img, y_label, cv::Point(5, top - 10), cv::FONT_HERSHEY_SIMPLEX, 0.5, ink, 1, cv::LINE_AA);
  int legend = 0;
  for (const auto& s : series) {
    for (std::size_t k = 0; k < s.y.size() && k < n.size(); ++k) {
      if (!(s.y[k] > 0)) continue;
      cv::circle(img, px(n[k], s.y[k]), 4, scalar(s.color), cv::FILLED, cv::LINE_AA);
      if (k > 0 && s.y[k - 1] > 0) cv::line(img, px(n[k - 1], s.y[k - 1]), px(n[k], s.y[k]), scalar(s.color), 2, cv::LINE_AA);
    }
    const cv::Point at(left + 15, top + 25 + 22 * legend++);
    cv::line(img, at, at + cv::Point(25, 0), scalar(s.color), 3);
    cv::putText(img, s.name, at + cv::Point(32, 5), cv::FONT_HERSHEY_SIMPLEX, 0.5, ink, 1, cv::LINE_AA);
  }
  return encodePng(img);
}

}  // namespace selfloc::coop
