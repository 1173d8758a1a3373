#include "sensors/floorcam/floor_mapping.h"

#include <cmath>
#include <string>

#include <opencv2/imgproc.hpp>

#include "engine/error.h"

namespace selfloc::floorcam {

void FloorMappingOptions::validate() const {
  if (column_step_px < 1)
    throw InvalidArgument("floor mapping: column_step_px must be >= 1, got " + std::to_string(column_step_px));
  if (!std::isfinite(max_range_m) || max_range_m <= 0.0)
    throw InvalidArgument("floor mapping: max_range_m must be > 0, got " + std::to_string(max_range_m));
  if (min_obstacle_px < 1)
    throw InvalidArgument("floor mapping: min_obstacle_px must be >= 1, got " + std::to_string(min_obstacle_px));
  if (min_obstacle_width_px < 1 || min_obstacle_width_px > 1000)
    throw InvalidArgument("floor mapping: min_obstacle_width_px must be in [1, 1000], got " +
                          std::to_string(min_obstacle_width_px));
}

FloorMappingStats voteFloorMask(VoteGrid& grid, const cv::Mat& mask, const vision::FloorCalibration& calib,
                                const Pose2& pose, const FloorMappingOptions& o) {
  o.validate();
  if (mask.type() != CV_8UC1 || mask.cols != calib.image_width || mask.rows != calib.image_height)
    throw InvalidArgument("floor mapping: the mask (" + std::to_string(mask.cols) + " x " + std::to_string(mask.rows) +
                          ") must be 8-bit single-channel of the calibration's size (" +
                          std::to_string(calib.image_width) + " x " + std::to_string(calib.image_height) + ")");
  FloorMappingStats stats;
  cv::Mat opened;
  if (o.min_obstacle_width_px > 1) {
    cv::Mat obstacle = mask == 0;
    const int w = o.min_obstacle_width_px;
    cv::morphologyEx(obstacle, obstacle, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(w, w)));
    opened = obstacle == 0;
  }
  const cv::Mat& free = opened.empty() ? mask : opened;
  const int H = mask.rows;
  for (int u = o.column_step_px / 2; u < mask.cols; u += o.column_step_px) {
    const auto start = vision::pixelToFloor(calib, Vec2(u, H - 1));
    if (!start || start->norm() > o.max_range_m) continue;
    Vec2 last_free = *start;
    bool hit = false;
    Vec2 contact = *start;
    for (int v = H - 1; v >= 0; --v) {
      const auto p = vision::pixelToFloor(calib, Vec2(u, v));
      if (!p || p->norm() > o.max_range_m) break;
      if (free.at<std::uint8_t>(v, u)) {
        last_free = *p;
        continue;
      }
      // The run of non-free pixels must be long enough to be an obstacle rather than a speck.
      int run = 0;
      while (v - run >= 0 && run < o.min_obstacle_px && !free.at<std::uint8_t>(v - run, u)) ++run;
      if (run >= o.min_obstacle_px || v - run < 0) {
        hit = true;
        contact = *p;
        break;
      }
      v -= run - 1;
    }
    const Vec2 a = pose.apply(*start);
    const Vec2 b = pose.apply(hit ? contact : last_free);
    if ((b - a).norm() < 1e-9 && !hit) continue;
    grid.addRay(a, b, hit);
    ++stats.rays;
    stats.hits += hit;
    if (hit) stats.contacts.push_back(contact);
  }
  return stats;
}

}  // namespace selfloc::floorcam
