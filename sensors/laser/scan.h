#pragma once
// Laser scans in the sense of ROS sensor_msgs/LaserScan, with the beam-angle and valid-range rules of
// ../shared/BENCHMARK.md ("Reading the logs").
#include <cstddef>
#include <vector>

#include "engine/geometry/pose2.h"

namespace selfloc::laser {

struct LaserScan {
  double angle_min = 0.0;        // radians, angle of ray 0 in the laser frame
  double angle_increment = 0.0;  // radians between rays
  double range_min = 0.05;       // metres; a ray is valid when range_min < r < range_max
  double range_max = 40.0;       // metres
  std::vector<double> ranges;    // metres
  double stamp = 0.0;            // seconds
  Pose2 laser_offset;            // pose of the laser in the robot frame (PARAM robot_frontlaser_offset)

  std::size_t size() const { return ranges.size(); }
  double angle(std::size_t k) const { return angle_min + static_cast<double>(k) * angle_increment; }
  bool valid(std::size_t k) const { return ranges[k] > range_min && ranges[k] < range_max; }
  // End point of ray k in the robot frame (laser offset applied). Requires k < size(); does not check
  // valid(k) (an invalid ray gives the point its raw range says).
  Vec2 point(std::size_t k) const;
  // End points of the valid rays, in ray order (robot frame).
  std::vector<Vec2> validPoints() const;
};

// The 180 degree fan of a CARMEN FLASER line with n rays: n odd: a_k = -pi/2 + k*pi/(n-1);
// n even: a_k = -pi/2 + k*pi/n. Sets angle_min and angle_increment and resizes `ranges` to n (values
// already there are kept). Throws InvalidArgument when n < 2 (the formulas need two rays).
void setCarmenFan(LaserScan& scan, std::size_t n);

}  // namespace selfloc::laser
