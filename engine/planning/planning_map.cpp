#include "engine/planning/planning_map.h"

#include <cmath>
#include <cstdio>

#include "engine/error.h"

namespace selfloc::planning {

PlanningMap buildPlanningMap(const OccupancyGrid& grid, const ObstacleOptions& obstacles, const GrowOptions& grow) {
  grow.validate();
  PlanningMap m;
  m.grid = grid;
  m.mask = obstacleMask(grid, obstacles, &m.stats);
  m.rings = obstacleRings(m.mask, obstacles, &m.stats);
  m.grown = growObstacles(m.rings, grow);
  return m;
}

std::string formatPoint(const Vec2& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.3f, %.3f)", p.x(), p.y());
  return buf;
}

void checkEndpointCells(const PlanningMap& map, const Vec2& p, const std::string& what) {
  const OccupancyGrid& g = map.grid;
  if (!p.allFinite()) throw InvalidArgument(what + " must be finite");
  const Vec2 hi = g.origin + g.resolution * Vec2(static_cast<double>(g.width), static_cast<double>(g.height));
  if (p.x() < g.origin.x() || p.y() < g.origin.y() || p.x() >= hi.x() || p.y() >= hi.y())
    throw InvalidArgument(what + " " + formatPoint(p) + " is off the map: it covers x " + std::to_string(g.origin.x()) +
                          " .. " + std::to_string(hi.x()) + ", y " + std::to_string(g.origin.y()) + " .. " +
                          std::to_string(hi.y()) + " m");
  // Every cell whose closed square holds p: a point on the face of an obstacle cell is in it.
  const double e = 1e-9;
  const double fx = (p.x() - map.mask.origin.x()) / map.mask.resolution, fy = (p.y() - map.mask.origin.y()) / map.mask.resolution;
  long cx = static_cast<long>(std::floor(fx)), cy = static_cast<long>(std::floor(fy));
  bool hit = map.mask.at(cx, cy);
  for (const double dx : {-e, e})
    for (const double dy : {-e, e}) {
      const long qx = static_cast<long>(std::floor(fx + dx)), qy = static_cast<long>(std::floor(fy + dy));
      if (!hit && map.mask.at(qx, qy)) {
        hit = true;
        cx = qx;
        cy = qy;
      }
    }
  if (hit) {
    const long gx = cx - map.mask.pad, gy = cy - map.mask.pad;
    const CellState s = g.at(gx, gy);
    throw InvalidArgument(what + " " + formatPoint(p) + " is inside an obstacle (cell " + std::to_string(gx) + ", " +
                          std::to_string(gy) + (s == CellState::Unknown ? ": unknown space" : "") + ")");
  }
}

}  // namespace selfloc::planning
