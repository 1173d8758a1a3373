#pragma once
// The free-floor polygon of CAMERA.md (`floorcam analyze`): the outline in pixels mapped to the floor
// of the robot frame with the calibration (eqs. 7-8), rays that miss the floor or meet it beyond
// max_range_m clipped to max_range_m.
#include <opencv2/core.hpp>
#include <vector>

#include "engine/geometry/pose2.h"
#include "engine/vision/floor_projection.h"

namespace selfloc::floorcam {

std::vector<Vec2> polygonToFloor(const std::vector<cv::Point>& polygon_px, const vision::FloorCalibration& calib,
                                 double max_range_m = 10.0);

// The polygon (robot frame) drawn back into a mask of the calibration's size through eq. 6: 255 inside.
// Vertices behind the camera are dropped. For evaluation.
cv::Mat polygonMask(const std::vector<Vec2>& polygon_robot, const vision::FloorCalibration& calib);

}  // namespace selfloc::floorcam
