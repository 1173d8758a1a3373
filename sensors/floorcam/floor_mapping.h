#pragma once
// Mapping (paper section 2.3): the free-floor mask of a frame projected on the floor at the robot's
// pose and voted into the vote grid. Each sampled image column is a ray along the floor: from the
// floor point of its bottom pixel up the column to the first non-free pixel, whose floor point is the
// obstacle's contact with the floor (the lowest pixel of an obstacle standing on the floor). The cells
// the ray crosses are voted free and the contact cell occupied (VoteGrid::addRay); a column free up
// to max_range_m (or to the top of the image) is a free ray without a hit.
#include <vector>

#include <opencv2/core.hpp>

#include "engine/geometry/pose2.h"
#include "engine/vision/floor_projection.h"
#include "engine/grid/vote_grid.h"

namespace selfloc::floorcam {

struct FloorMappingOptions {
  int column_step_px = 4;      // every n-th image column is a ray
  double max_range_m = 4.0;    // floor farther from the robot than this is not mapped (coarse pixels)
  int min_obstacle_px = 3;     // a non-free run shorter than this (pixels up the column) is skipped
  // > 1: the non-free pixels are first opened with a square of this side, so that only obstacles at
  // least this wide (and high) in the image remain: the grout lines of tiles near the camera, a few
  // pixels wide and running up the image, are otherwise taken for obstacles at the robot's feet. 1: off.
  int min_obstacle_width_px = 1;
  void validate() const;       // InvalidArgument naming the option
};

struct FloorMappingStats {
  std::size_t rays = 0;
  std::size_t hits = 0;
  std::vector<Vec2> contacts;  // the obstacles' floor contacts that were voted, in the robot frame
};

// Votes one frame's mask (CV_8UC1, 255 free, the calibration's size) seen from robot_pose_world.
// Throws InvalidArgument when the mask's size differs from the calibration's.
FloorMappingStats voteFloorMask(VoteGrid& grid, const cv::Mat& mask, const vision::FloorCalibration& calib,
                                const Pose2& robot_pose_world, const FloorMappingOptions& options = {});

}  // namespace selfloc::floorcam
