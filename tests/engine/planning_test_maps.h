#pragma once
// Small grids for the planning tests, and an independent collision check: the distance from a segment
// to the raw obstacle cells (squares), computed without any of the planner's geometry.
#include <algorithm>
#include <cmath>
#include <vector>

#include "engine/grid/occupancy_grid.h"
#include "engine/geometry/pose2.h"

namespace selfloc::planning::test {

// A grid of free cells covering [x0, x1) x [y0, y1) at `res`.
inline OccupancyGrid freeGrid(double x0, double y0, double x1, double y1, double res) {
  OccupancyGrid g;
  g.resolution = res;
  g.origin = Vec2(x0, y0);
  g.width = static_cast<long>(std::lround((x1 - x0) / res));
  g.height = static_cast<long>(std::lround((y1 - y0) / res));
  g.cells.assign(static_cast<std::size_t>(g.width * g.height), CellState::Free);
  return g;
}

// Marks the cells whose centres lie in [x0, x1] x [y0, y1] with state s.
inline void fillRect(OccupancyGrid& g, double x0, double y0, double x1, double y1,
                     CellState s = CellState::Obstacle) {
  for (long y = 0; y < g.height; ++y)
    for (long x = 0; x < g.width; ++x) {
      const Vec2 c = g.cellCenter(x, y);
      if (c.x() >= x0 && c.x() <= x1 && c.y() >= y0 && c.y() <= y1)
        g.cells[static_cast<std::size_t>(y * g.width + x)] = s;
    }
}

// A frame of obstacle cells `t` metres thick along the grid's border.
inline void border(OccupancyGrid& g, double t) {
  const double x0 = g.origin.x(), y0 = g.origin.y();
  const double x1 = x0 + g.resolution * static_cast<double>(g.width), y1 = y0 + g.resolution * static_cast<double>(g.height);
  fillRect(g, x0, y0, x0 + t, y1);
  fillRect(g, x1 - t, y0, x1, y1);
  fillRect(g, x0, y0, x1, y0 + t);
  fillRect(g, x0, y1 - t, x1, y1);
}

inline double pointBoxDistance(const Vec2& p, const Vec2& lo, const Vec2& hi) {
  const double dx = std::max({lo.x() - p.x(), 0.0, p.x() - hi.x()});
  const double dy = std::max({lo.y() - p.y(), 0.0, p.y() - hi.y()});
  return std::hypot(dx, dy);
}

inline double pointSegmentDistance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 d = b - a;
  const double l2 = d.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(d) / l2, 0.0, 1.0) : 0.0;
  return (a + t * d - p).norm();
}

inline bool segmentHitsBox(const Vec2& a, const Vec2& b, const Vec2& lo, const Vec2& hi) {
  double t0 = 0, t1 = 1;
  const Vec2 d = b - a;
  for (int k = 0; k < 2; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (a[k] < lo[k] || a[k] > hi[k]) return false;
      continue;
    }
    double ta = (lo[k] - a[k]) / d[k], tb = (hi[k] - a[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

// Distance between segment a-b and the square cell [lo, hi]: 0 when they meet, otherwise attained at
// a vertex of one of them.
inline double segmentBoxDistance(const Vec2& a, const Vec2& b, const Vec2& lo, const Vec2& hi) {
  if (segmentHitsBox(a, b, lo, hi)) return 0.0;
  double d = std::min(pointBoxDistance(a, lo, hi), pointBoxDistance(b, lo, hi));
  for (const Vec2& c : {lo, hi, Vec2(lo.x(), hi.y()), Vec2(hi.x(), lo.y())}) d = std::min(d, pointSegmentDistance(c, a, b));
  return d;
}

// The smallest distance from the path to an obstacle cell of g (cells outside g are not looked at).
inline double pathClearance(const std::vector<Vec2>& path, const OccupancyGrid& g, bool unknown_too = true) {
  double best = 1e300;
  for (long y = 0; y < g.height; ++y)
    for (long x = 0; x < g.width; ++x) {
      const CellState s = g.at(x, y);
      if (s == CellState::Free || (s == CellState::Unknown && !unknown_too)) continue;
      const Vec2 lo = g.origin + g.resolution * Vec2(static_cast<double>(x), static_cast<double>(y));
      const Vec2 hi = lo + Vec2::Constant(g.resolution);
      for (std::size_t i = 1; i < path.size(); ++i) best = std::min(best, segmentBoxDistance(path[i - 1], path[i], lo, hi));
    }
  return best;
}

}  // namespace selfloc::planning::test
