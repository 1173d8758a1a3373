#include "robot/exploration/frontiers.h"

#include <cmath>
#include <algorithm>
#include <deque>
#include <limits>

namespace selfloc::exploration {

FrontierTarget nearestFrontier(const OccupancyGrid& map, const planning::GridPlanner& reach, const Vec2& from,
                               double reach_m, std::size_t min_cells, const std::vector<Vec2>& avoid,
                               double avoid_radius_m) {
  FrontierTarget t;
  const long W = map.width, H = map.height;
  if (W == 0 || H == 0) return t;
  const std::size_t n = static_cast<std::size_t>(W * H);
  std::vector<std::uint8_t> frontier(n, 0);
  for (long y = 0; y < H; ++y)
    for (long x = 0; x < W; ++x) {
      if (map.at(x, y) != CellState::Free) continue;
      if (map.at(x + 1, y) == CellState::Unknown || map.at(x - 1, y) == CellState::Unknown ||
          map.at(x, y + 1) == CellState::Unknown || map.at(x, y - 1) == CellState::Unknown)
        frontier[static_cast<std::size_t>(y * W + x)] = 1;
    }
  // Groups too small to count (a single unknown cell between two rays) are dropped.
  std::vector<std::uint8_t> keep(n, 0);
  std::vector<std::size_t> stack, group;
  std::vector<std::uint8_t> seen(n, 0);
  for (std::size_t s = 0; s < n; ++s) {
    if (!frontier[s] || seen[s]) continue;
    seen[s] = 1;
    stack.assign(1, s);
    group.clear();
    while (!stack.empty()) {
      const std::size_t c = stack.back();
      stack.pop_back();
      group.push_back(c);
      const long x = static_cast<long>(c % static_cast<std::size_t>(W)), y = static_cast<long>(c / static_cast<std::size_t>(W));
      for (long dy = -1; dy <= 1; ++dy)
        for (long dx = -1; dx <= 1; ++dx) {
          const long qx = x + dx, qy = y + dy;
          if (qx < 0 || qy < 0 || qx >= W || qy >= H) continue;
          const std::size_t m = static_cast<std::size_t>(qy * W + qx);
          if (frontier[m] && !seen[m]) {
            seen[m] = 1;
            stack.push_back(m);
          }
        }
    }
    if (group.size() < min_cells) continue;
    for (std::size_t c : group) keep[c] = 1;
    t.frontier_cells += group.size();
  }
  // Cells within reach_m of a kept frontier cell.
  std::vector<std::uint8_t> near(n, 0);
  const long k = static_cast<long>(std::ceil(reach_m / map.resolution));
  for (long y = 0; y < H; ++y)
    for (long x = 0; x < W; ++x) {
      if (!keep[static_cast<std::size_t>(y * W + x)]) continue;
      for (long dy = -k; dy <= k; ++dy)
        for (long dx = -k; dx <= k; ++dx) {
          const long qx = x + dx, qy = y + dy;
          if (qx < 0 || qy < 0 || qx >= W || qy >= H) continue;
          if (map.resolution * std::hypot(static_cast<double>(dx), static_cast<double>(dy)) > reach_m) continue;
          near[static_cast<std::size_t>(qy * W + qx)] = 1;
        }
    }
  const auto cellCentre = [&](long x, long y) { return map.cellCenter(x, y); };
  const auto avoided = [&](long x, long y) {
    const Vec2 c = cellCentre(x, y);
    for (const Vec2& a : avoid)
      if ((a - c).norm() < avoid_radius_m) return true;
    return false;
  };
  // Start: every free cell within 0.6 m of the robot, at its distance. The robot drives along the
  // grown obstacles' boundaries, so its own cell is often not wholly free, and the nearest free cell
  // alone may be a pocket cut off from the rest.
  const long sx = static_cast<long>(std::floor((from.x() - map.origin.x()) / map.resolution));
  const long sy = static_cast<long>(std::floor((from.y() - map.origin.y()) / map.resolution));
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  using Item = std::pair<double, std::size_t>;
  std::vector<Item> heap;
  const auto cmp = [](const Item& a, const Item& b) { return a.first > b.first; };
  const long m0 = static_cast<long>(std::ceil(0.6 / map.resolution));
  for (long dy = -m0; dy <= m0; ++dy)
    for (long dx = -m0; dx <= m0; ++dx) {
      const long qx = sx + dx, qy = sy + dy;
      const double d = std::hypot(static_cast<double>(dx), static_cast<double>(dy));
      if (d > static_cast<double>(m0) || !reach.cellFree(qx, qy)) continue;
      const std::size_t c = static_cast<std::size_t>(qy * W + qx);
      dist[c] = d;
      heap.push_back({d, c});
    }
  std::make_heap(heap.begin(), heap.end(), cmp);
  // Dijkstra on 8-connected free cells (steps 1 and sqrt 2), first near cell wins.
  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), cmp);
    const auto [d, c] = heap.back();
    heap.pop_back();
    if (d > dist[c]) continue;
    const long x = static_cast<long>(c % static_cast<std::size_t>(W)), y = static_cast<long>(c / static_cast<std::size_t>(W));
    if (near[c] && !avoided(x, y)) {
      t.found = true;
      t.point = cellCentre(x, y);
      t.distance_m = d * map.resolution;
      return t;
    }
    for (long dy = -1; dy <= 1; ++dy)
      for (long dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const long qx = x + dx, qy = y + dy;
        if (!reach.cellFree(qx, qy)) continue;
        if (dx != 0 && dy != 0 && (!reach.cellFree(qx, y) || !reach.cellFree(x, qy))) continue;
        const std::size_t m = static_cast<std::size_t>(qy * W + qx);
        const double nd = d + ((dx != 0 && dy != 0) ? std::sqrt(2.0) : 1.0);
        if (nd < dist[m]) {
          dist[m] = nd;
          heap.push_back({nd, m});
          std::push_heap(heap.begin(), heap.end(), cmp);
        }
      }
  }
  return t;
}

}  // namespace selfloc::exploration
