#include "robot/exploration/coverage.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/error.h"

namespace selfloc::exploration {
namespace {
double pointSegment(const Vec2& p, const Segment& s) {
  const Vec2 d = s.b - s.a;
  const double l2 = d.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - s.a).dot(d) / l2, 0.0, 1.0) : 0.0;
  return (s.a + t * d - p).norm();
}
}  // namespace

ReachableArea reachableArea(const std::vector<Segment>& obstacles, const Vec2& start, double robot_width_m,
                            double res) {
  if (obstacles.empty()) throw InvalidArgument("reachableArea: the world has no obstacle");
  Vec2 lo = obstacles[0].a, hi = obstacles[0].a;
  for (const Segment& s : obstacles) {
    lo = lo.cwiseMin(s.a).cwiseMin(s.b);
    hi = hi.cwiseMax(s.a).cwiseMax(s.b);
  }
  ReachableArea a;
  a.resolution = res;
  const long x0 = static_cast<long>(std::floor(lo.x() / res)) - 1, y0 = static_cast<long>(std::floor(lo.y() / res)) - 1;
  const long x1 = static_cast<long>(std::floor(hi.x() / res)) + 1, y1 = static_cast<long>(std::floor(hi.y() / res)) + 1;
  a.origin = res * Vec2(static_cast<double>(x0), static_cast<double>(y0));
  a.width = x1 - x0 + 1;
  a.height = y1 - y0 + 1;
  const std::size_t n = static_cast<std::size_t>(a.width * a.height);
  const auto centre = [&](long x, long y) -> Vec2 {
    return a.origin + res * Vec2(static_cast<double>(x) + 0.5, static_cast<double>(y) + 0.5);
  };
  std::vector<double> clear(n);
  for (long y = 0; y < a.height; ++y)
    for (long x = 0; x < a.width; ++x) {
      double c = std::numeric_limits<double>::infinity();
      for (const Segment& s : obstacles) c = std::min(c, pointSegment(centre(x, y), s));
      clear[static_cast<std::size_t>(y * a.width + x)] = c;
    }
  const double r = robot_width_m / 2;
  const long sx = static_cast<long>(std::floor((start.x() - a.origin.x()) / res));
  const long sy = static_cast<long>(std::floor((start.y() - a.origin.y()) / res));
  if (sx < 0 || sy < 0 || sx >= a.width || sy >= a.height || clear[static_cast<std::size_t>(sy * a.width + sx)] < r)
    throw InvalidArgument("reachableArea: the start is off the plan or nearer an obstacle than half the robot's width");
  // The centre's reachable cells (4-connected through cells clear by r) ...
  std::vector<std::uint8_t> centre_ok(n, 0);
  std::vector<std::size_t> stack{static_cast<std::size_t>(sy * a.width + sx)};
  centre_ok[stack[0]] = 1;
  while (!stack.empty()) {
    const std::size_t c = stack.back();
    stack.pop_back();
    const long x = static_cast<long>(c % static_cast<std::size_t>(a.width)), y = static_cast<long>(c / static_cast<std::size_t>(a.width));
    const long nx[4] = {x + 1, x - 1, x, x}, ny[4] = {y, y, y + 1, y - 1};
    for (int k = 0; k < 4; ++k) {
      if (nx[k] < 0 || ny[k] < 0 || nx[k] >= a.width || ny[k] >= a.height) continue;
      const std::size_t m = static_cast<std::size_t>(ny[k] * a.width + nx[k]);
      if (centre_ok[m] || clear[m] < r) continue;
      centre_ok[m] = 1;
      stack.push_back(m);
    }
  }
  // ... and the cells within r of them (the body), not touching an obstacle (clear by a cell's
  // half diagonal plus a margin).
  a.cells.assign(n, 0);
  const long k = static_cast<long>(std::ceil(r / res));
  for (long y = 0; y < a.height; ++y)
    for (long x = 0; x < a.width; ++x) {
      if (!centre_ok[static_cast<std::size_t>(y * a.width + x)]) continue;
      for (long dy = -k; dy <= k; ++dy)
        for (long dx = -k; dx <= k; ++dx) {
          const long qx = x + dx, qy = y + dy;
          if (qx < 0 || qy < 0 || qx >= a.width || qy >= a.height) continue;
          if (res * std::hypot(static_cast<double>(dx), static_cast<double>(dy)) > r) continue;
          const std::size_t m = static_cast<std::size_t>(qy * a.width + qx);
          if (clear[m] > res * 1.5) a.cells[m] = 1;
        }
    }
  a.count = static_cast<std::size_t>(std::count(a.cells.begin(), a.cells.end(), 1));
  return a;
}

double coverage(const ReachableArea& a, const VoteGrid& map) {
  if (a.count == 0) return 0.0;
  const long ox = static_cast<long>(std::lround(a.origin.x() / a.resolution));
  const long oy = static_cast<long>(std::lround(a.origin.y() / a.resolution));
  std::size_t seen = 0;
  for (long y = 0; y < a.height; ++y)
    for (long x = 0; x < a.width; ++x)
      if (a.cells[static_cast<std::size_t>(y * a.width + x)] && map.state(ox + x, oy + y) == CellState::Free) ++seen;
  return static_cast<double>(seen) / static_cast<double>(a.count);
}

}  // namespace selfloc::exploration
