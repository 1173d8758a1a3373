#pragma once
// The space a partial map's sensor saw to be empty: along each bearing from the sensor, everything
// nearer than the measured range. A transformation that puts the other map's walls inside it
// contradicts an observation, which the segment measure alone cannot see (two corridors shifted along
// their axis match just as well). Sensor-independent: any sensor that measures free range per bearing
// can fill it.
#include <cstddef>
#include <vector>

#include "engine/geometry/pose2.h"
#include "engine/geometry/segment.h"

namespace selfloc {

struct FreeSpace {
  Pose2 sensor;                // sensor pose in the map frame
  double angle_min = 0.0;      // radians, bearing of entry 0 in the sensor frame
  double angle_increment = 0.0;
  std::vector<float> range;    // metres seen free along each bearing; 0: unknown (no valid return)

  bool empty() const { return range.empty(); }
  // True when p (map frame) lies deeper than `margin` inside the free space along its bearing (and
  // along both neighbouring bearings, so the edges of an opening do not count).
  bool contains(const Vec2& p, double margin) const { return containsInSensorFrame(sensor.inverse().apply(p), margin); }
  // The same for a point already in the sensor frame (callers testing many points invert once).
  bool containsInSensorFrame(const Vec2& q, double margin) const;
};

// Length (metres) of the segments, moved by T, that lies inside `free` (sampled every `step` metres).
double freeSpaceConflict(const FreeSpace& free, const std::vector<Segment>& segments, const Pose2& T,
                         double margin, double step);

// How many of the returns of `points` (every `stride`-th ray with a return, in the frame of the map that
// holds `points`), moved by T into the frame of the map that holds `free`, lie inside `free` as
// `FreeSpace::contains` says. The returns include what the segments drop (clutter, short pieces), so
// they see contradictions the segments cannot.
std::size_t pointConflict(const FreeSpace& free, const FreeSpace& points, const Pose2& T, double margin,
                          std::size_t stride);

// The returns of every `stride`-th ray of `free` that has one, in its sensor's frame, with that
// sensor's pose: what pointConflict needs of them, computed once for a map scored many times.
struct SensorReturns {
  Pose2 sensor;
  std::vector<Vec2> points;
};
SensorReturns sensorReturns(const FreeSpace& free, std::size_t stride);

// pointConflict on returns taken beforehand (the same count as from their FreeSpace and stride).
std::size_t pointConflict(const FreeSpace& free, const SensorReturns& returns, const Pose2& T,
                          double margin);

}  // namespace selfloc
