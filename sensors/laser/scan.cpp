// LaserScan helpers: ray end points and the CARMEN 180 degree fan (BENCHMARK.md, "Reading the logs").
#include "sensors/laser/scan.h"

#include <cmath>
#include <numbers>
#include <string>

#include "engine/error.h"

namespace selfloc::laser {

Vec2 LaserScan::point(std::size_t k) const {
  const double a = angle(k);
  const double r = ranges[k];
  // The ray lives in the laser frame; laser_offset moves it into the robot frame.
  return laser_offset.apply(Vec2(r * std::cos(a), r * std::sin(a)));
}

std::vector<Vec2> LaserScan::validPoints() const {
  std::vector<Vec2> out;
  out.reserve(size());
  for (std::size_t k = 0; k < size(); ++k)
    if (valid(k)) out.push_back(point(k));
  return out;
}

void setCarmenFan(LaserScan& scan, std::size_t n) {
  // Both formulas divide by n or n - 1: a fan needs two rays to have a spacing at all.
  if (n < 2) {
    throw InvalidArgument("setCarmenFan: a 180 degree fan needs at least 2 rays, got " + std::to_string(n));
  }
  // n odd (181, 361): the rays include both ends of the half circle. n even (180, 360): they start at
  // -pi/2 and stop one increment short of +pi/2, the layout of the SICK modes these logs were taken in.
  const double pi = std::numbers::pi;
  scan.angle_min = -pi / 2.0;
  scan.angle_increment = (n % 2 == 1) ? pi / static_cast<double>(n - 1) : pi / static_cast<double>(n);
  scan.ranges.resize(n);
}

}  // namespace selfloc::laser
