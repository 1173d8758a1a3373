#pragma once
// Line segments: the paper's sensor-independent map representation (section 4:
// "the devised localization method is actually independent from the sensor ... provided that they are
// sets of segments").
#include <cmath>
#include <numbers>
#include <vector>

#include "engine/geometry/pose2.h"

namespace selfloc {

// Segments are directed: the side they were seen from is on the left of a -> b. A laser gives this for
// free (points in scan order run counter-clockwise around the sensor), and it is invariant under
// rigid motion, so a wall seen from two places has the same direction in both partial maps. That
// removes the half-turn ambiguity of matching undirected lines.
struct Segment {
  Vec2 a = Vec2::Zero();
  Vec2 b = Vec2::Zero();

  double length() const { return (b - a).norm(); }
  Vec2 midpoint() const { return 0.5 * (a + b); }
  Vec2 unitDirection() const { return (b - a).normalized(); }
  // Direction of a -> b in (-pi, pi].
  double direction() const { return std::atan2(b.y() - a.y(), b.x() - a.x()); }
  // Undirected orientation in [0, pi): what the orientation histogram of section 4 buckets.
  double orientation() const {
    double o = std::fmod(direction(), std::numbers::pi);
    return o < 0 ? o + std::numbers::pi : o;
  }
  Segment transformed(const Pose2& T) const { return {T.apply(a), T.apply(b)}; }
};

// Smallest angle between two undirected orientations, in [0, pi/2].
inline double orientationDifference(double o1, double o2) {
  double d = std::fmod(std::abs(o1 - o2), std::numbers::pi);
  return d > std::numbers::pi / 2 ? std::numbers::pi - d : d;
}

// Smallest angle between two directions, in [0, pi].
inline double directionDifference(double d1, double d2) { return std::abs(wrapAngle(d1 - d2)); }

}  // namespace selfloc
