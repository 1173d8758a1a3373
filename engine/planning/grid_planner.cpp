#include "engine/planning/grid_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "engine/error.h"
#include "engine/grid/vote_grid.h"

namespace selfloc::planning {

bool squareMeetsPiece(const ConvexPiece& c, const Vec2& lo, const Vec2& hi, double tol) {
  // Separating axes: the square's (the bounding boxes) and the piece's sides.
  if (hi.x() <= c.lo.x() + tol || lo.x() >= c.hi.x() - tol || hi.y() <= c.lo.y() + tol || lo.y() >= c.hi.y() - tol)
    return false;
  for (std::size_t i = 0; i < c.normal.size(); ++i) {
    const Vec2& n = c.normal[i];
    const double mx = std::max(n.x() * lo.x(), n.x() * hi.x()) + std::max(n.y() * lo.y(), n.y() * hi.y());
    if (mx <= c.offset[i] + tol) return false;
  }
  return true;
}

GridPlanner::GridPlanner(const GrownObstacles& obstacles, const Vec2& origin, double resolution, long width,
                         long height, const GridPlannerOptions& options, double tolerance)
    : origin_(origin), res_(resolution), width_(width), height_(height), options_(options) {
  options_.validate();
  if (!(std::isfinite(resolution) && resolution > 0) || !origin.allFinite() || width < 0 || height < 0 ||
      static_cast<double>(width) * static_cast<double>(height) > static_cast<double>(VoteGrid::kMaxCells))
    throw InvalidArgument("GridPlanner: bad grid geometry");
  blocked_.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0);
  for (const ConvexPiece& c : obstacles.pieces) {
    const long x0 = std::max(0L, static_cast<long>(std::floor((c.lo.x() - origin.x()) / res_)));
    const long x1 = std::min(width - 1, static_cast<long>(std::floor((c.hi.x() - origin.x()) / res_)));
    const long y0 = std::max(0L, static_cast<long>(std::floor((c.lo.y() - origin.y()) / res_)));
    const long y1 = std::min(height - 1, static_cast<long>(std::floor((c.hi.y() - origin.y()) / res_)));
    for (long y = y0; y <= y1; ++y)
      for (long x = x0; x <= x1; ++x) {
        std::uint8_t& b = blocked_[static_cast<std::size_t>(y * width + x)];
        if (b) continue;
        const Vec2 lo = origin + res_ * Vec2(static_cast<double>(x), static_cast<double>(y));
        if (squareMeetsPiece(c, lo, lo + Vec2::Constant(res_), tolerance)) b = 1;
      }
  }
}

std::size_t GridPlanner::freeCells() const {
  return static_cast<std::size_t>(std::count(blocked_.begin(), blocked_.end(), 0));
}

bool GridPlanner::pointInFreeCell(const Vec2& p) const {
  if (!p.allFinite()) return false;
  const double fx = std::floor((p.x() - origin_.x()) / res_), fy = std::floor((p.y() - origin_.y()) / res_);
  if (fx < 0 || fy < 0 || fx >= static_cast<double>(width_) || fy >= static_cast<double>(height_)) return false;
  return cellFree(static_cast<long>(fx), static_cast<long>(fy));
}

PlanResult GridPlanner::plan(const Vec2& start, const Vec2& goal) const {
  PlanResult r;
  if (!pointInFreeCell(start) || !pointInFreeCell(goal)) return r;
  const auto cellOf = [&](const Vec2& p) {
    return std::pair<long, long>{static_cast<long>(std::floor((p.x() - origin_.x()) / res_)),
                                 static_cast<long>(std::floor((p.y() - origin_.y()) / res_))};
  };
  const auto [sx, sy] = cellOf(start);
  const std::pair<long, long> goal_cell = cellOf(goal);
  const long gx = goal_cell.first, gy = goal_cell.second;  // plain variables: lambdas capture them (C++17 bindings cannot be)
  const std::size_t W = static_cast<std::size_t>(width_);
  const std::uint32_t s = static_cast<std::uint32_t>(static_cast<std::size_t>(sy) * W + static_cast<std::size_t>(sx));
  const std::uint32_t t = static_cast<std::uint32_t>(static_cast<std::size_t>(gy) * W + static_cast<std::size_t>(gx));
  const std::size_t N = blocked_.size();
  std::vector<double> g(N, std::numeric_limits<double>::infinity());
  std::vector<std::uint32_t> parent(N, std::numeric_limits<std::uint32_t>::max());
  std::vector<std::uint8_t> closed(N, 0);
  const double diag = std::sqrt(2.0);
  // Octile distance in cells: consistent for 8-connected moves.
  const auto h = [&](long x, long y) {
    const double dx = std::abs(static_cast<double>(x - gx)), dy = std::abs(static_cast<double>(y - gy));
    return std::max(dx, dy) + (diag - 1) * std::min(dx, dy);
  };
  using Item = std::pair<double, std::uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  g[s] = 0;
  open.push({h(sx, sy), s});
  constexpr long DX[8] = {1, -1, 0, 0, 1, 1, -1, -1}, DY[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  bool found = false;
  while (!open.empty()) {
    const auto [f, c] = open.top();
    open.pop();
    if (closed[c]) continue;
    closed[c] = 1;
    if (c == t) {
      found = true;
      break;
    }
    if (++r.expanded > options_.max_expansions) break;
    const long x = static_cast<long>(c % W), y = static_cast<long>(c / W);
    for (int k = 0; k < 8; ++k) {
      const long nx = x + DX[k], ny = y + DY[k];
      if (!cellFree(nx, ny)) continue;
      if (k >= 4 && (!cellFree(nx, y) || !cellFree(x, ny))) continue;  // no corner cutting
      const std::uint32_t n = static_cast<std::uint32_t>(static_cast<std::size_t>(ny) * W + static_cast<std::size_t>(nx));
      if (closed[n]) continue;
      const double ng = g[c] + (k >= 4 ? diag : 1.0);
      if (ng >= g[n]) continue;
      g[n] = ng;
      parent[n] = c;
      open.push({ng + h(nx, ny), n});
    }
  }
  if (!found) return r;
  r.found = true;
  r.path.push_back(goal);
  for (std::uint32_t c = t;; c = parent[c]) {
    const long x = static_cast<long>(c % W), y = static_cast<long>(c / W);
    r.path.push_back(origin_ + res_ * Vec2(static_cast<double>(x) + 0.5, static_cast<double>(y) + 0.5));
    if (c == s) break;
  }
  r.path.push_back(start);
  std::reverse(r.path.begin(), r.path.end());
  r.length_m = pathLength(r.path);
  return r;
}

}  // namespace selfloc::planning
