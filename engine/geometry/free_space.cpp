#include "engine/geometry/free_space.h"

#include <algorithm>
#include <cmath>

namespace selfloc {

bool FreeSpace::containsInSensorFrame(const Vec2& q, double margin) const {
  if (range.empty() || angle_increment == 0.0) return false;
  const double r = q.norm();
  const double k = (std::atan2(q.y(), q.x()) - angle_min) / angle_increment;
  const long c = std::lround(k);
  if (c < 1 || c + 1 >= static_cast<long>(range.size())) return false;
  const float lo = std::min({range[c - 1], range[c], range[c + 1]});
  return lo > 0 && r < lo - margin;
}

double freeSpaceConflict(const FreeSpace& free, const std::vector<Segment>& segments, const Pose2& T,
                         double margin, double step) {
  if (free.empty()) return 0.0;
  const Pose2 to_sensor = free.sensor.inverse() * T;
  const PoseApplier apply(to_sensor);  // s.transformed(to_sensor), the same bits
  double conflict = 0.0;
  for (const Segment& s : segments) {
    const Segment m{apply(s.a), apply(s.b)};
    const double len = m.length();
    const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
    const double piece = len / n;
    for (int k = 0; k < n; ++k) {
      const Vec2 p = m.a + (m.b - m.a) * ((k + 0.5) / n);
      if (free.containsInSensorFrame(p, margin)) conflict += piece;
    }
  }
  return conflict;
}

SensorReturns sensorReturns(const FreeSpace& free, std::size_t stride) {
  SensorReturns out;
  out.sensor = free.sensor;
  for (std::size_t k = 0; k < free.range.size(); k += std::max<std::size_t>(1, stride)) {
    if (!(free.range[k] > 0)) continue;
    const double a = free.angle_min + static_cast<double>(k) * free.angle_increment;
    out.points.emplace_back(free.range[k] * std::cos(a), free.range[k] * std::sin(a));
  }
  return out;
}

std::size_t pointConflict(const FreeSpace& free, const SensorReturns& returns, const Pose2& T,
                          double margin) {
  if (free.empty() || returns.points.empty()) return 0;
  // Sensor frame of the returns -> sensor frame of `free`, composed once.
  const Pose2 to = free.sensor.inverse() * T * returns.sensor;
  const PoseApplier apply(to);
  std::size_t n = 0;
  for (const Vec2& p : returns.points) n += free.containsInSensorFrame(apply(p), margin);
  return n;
}

std::size_t pointConflict(const FreeSpace& free, const FreeSpace& points, const Pose2& T, double margin,
                          std::size_t stride) {
  if (free.empty() || points.empty()) return 0;
  return pointConflict(free, sensorReturns(points, stride), T, margin);
}

}  // namespace selfloc
