#include "robot/exploration/plan_picture.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "engine/error.h"
#include "robot/io/atomic_file.h"

namespace selfloc::exploration {

void writePlanPicture(const std::string& path, const OccupancyGrid& grid, const planning::GrownObstacles* grown,
                      const std::vector<Polyline>& lines, int max_side_px) {
  const long side = std::max(grid.width, grid.height);
  if (side <= 0) throw InvalidArgument("writePlanPicture: empty grid");
  const int scale = std::max(1, static_cast<int>(max_side_px / side));
  const int W = static_cast<int>(grid.width) * scale, H = static_cast<int>(grid.height) * scale;
  cv::Mat img(H, W, CV_8UC3);
  for (long y = 0; y < grid.height; ++y)
    for (long x = 0; x < grid.width; ++x) {
      const CellState s = grid.at(x, y);
      const cv::Vec3b c = s == CellState::Free ? cv::Vec3b(250, 250, 250) : s == CellState::Obstacle ? cv::Vec3b(0, 0, 0)
                                                                                                     : cv::Vec3b(170, 170, 170);
      const int row = static_cast<int>(grid.height - 1 - y) * scale;
      img(cv::Rect(static_cast<int>(x) * scale, row, scale, scale)).setTo(c);
    }
  // World -> pixel, sub-pixel by 8 for smooth lines (shift = 3).
  const auto px = [&](const Vec2& p) {
    const Vec2 q = (p - grid.origin) / grid.resolution * scale;
    return cv::Point(static_cast<int>(std::lround(q.x() * 8)), static_cast<int>(std::lround((H - q.y()) * 8)));
  };
  if (grown) {
    cv::Mat mask = cv::Mat::zeros(H, W, CV_8UC1);
    for (const planning::ConvexPiece& c : grown->pieces) {
      std::vector<cv::Point> poly;
      for (const Vec2& p : c.points) poly.push_back(px(p));
      cv::fillConvexPoly(mask, poly, cv::Scalar(255), cv::LINE_8, 3);
    }
    for (int r = 0; r < H; ++r)
      for (int c = 0; c < W; ++c)
        if (mask.at<std::uint8_t>(r, c)) {
          cv::Vec3b& v = img.at<cv::Vec3b>(r, c);
          v = cv::Vec3b(static_cast<std::uint8_t>(v[0] / 2 + 40), static_cast<std::uint8_t>(v[1] / 2 + 40),
                        static_cast<std::uint8_t>(v[2] / 2 + 120));
        }
  }
  for (const Polyline& l : lines) {
    std::vector<cv::Point> pts;
    for (const Vec2& p : l.points) pts.push_back(px(p));
    if (l.dots) {
      for (const cv::Point& q : pts)
        cv::circle(img, q, l.thickness_px * 8, cv::Scalar(l.rgb[2], l.rgb[1], l.rgb[0]), cv::FILLED, cv::LINE_AA, 3);
    } else if (pts.size() >= 2)
      cv::polylines(img, pts, false, cv::Scalar(l.rgb[2], l.rgb[1], l.rgb[0]), l.thickness_px, cv::LINE_AA, 3);
  }
  if (!lines.empty() && !lines[0].points.empty()) {
    const int rad = std::max(3, 2 * scale) * 8;
    cv::circle(img, px(lines[0].points.front()), rad, cv::Scalar(0, 160, 0), cv::FILLED, cv::LINE_AA, 3);
    cv::circle(img, px(lines[0].points.back()), rad, cv::Scalar(0, 0, 220), cv::FILLED, cv::LINE_AA, 3);
  }
  std::vector<std::uint8_t> png;
  if (!cv::imencode(".png", img, png)) throw IoError("cannot encode the PNG for " + path);
  writeFileAtomically(path, std::string(png.begin(), png.end()));
}

}  // namespace selfloc::exploration
