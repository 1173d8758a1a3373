#include "sensors/floorcam/free_floor_polygon.h"

#include <opencv2/imgproc.hpp>

#include <cmath>

namespace selfloc::floorcam {

std::vector<Vec2> polygonToFloor(const std::vector<cv::Point>& polygon_px, const vision::FloorCalibration& calib,
                                 double max_range_m) {
  std::vector<Vec2> out;
  out.reserve(polygon_px.size());
  for (const cv::Point& p : polygon_px) out.push_back(vision::pixelToFloorClipped(calib, Vec2(p.x, p.y), max_range_m));
  return out;
}

cv::Mat polygonMask(const std::vector<Vec2>& polygon_robot, const vision::FloorCalibration& calib) {
  cv::Mat mask(calib.image_height, calib.image_width, CV_8U, cv::Scalar(0));
  std::vector<cv::Point> px;
  for (const Vec2& p : polygon_robot)
    if (const auto uv = vision::projectToPixel(calib, p))
      px.emplace_back(static_cast<int>(std::lround(uv->x())), static_cast<int>(std::lround(uv->y())));
  if (px.size() >= 3) cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{px}, cv::Scalar(255));
  return mask;
}

}  // namespace selfloc::floorcam
