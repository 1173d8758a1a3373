#include "robot/exploration/generated_map.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "engine/error.h"

namespace selfloc::exploration {

OccupancyGrid generatedMap(const GeneratedMapOptions& o) {
  if (!(o.size_m > 0 && o.resolution_m > 0 && o.boxes >= 0 && o.min_side_m > 0 && o.max_side_m >= o.min_side_m))
    throw InvalidArgument("generatedMap: bad options");
  OccupancyGrid g;
  g.resolution = o.resolution_m;
  g.width = g.height = static_cast<long>(std::lround(o.size_m / o.resolution_m));
  g.cells.assign(static_cast<std::size_t>(g.width * g.height), CellState::Free);
  g.validate();
  const auto set = [&](long x, long y) {
    if (x >= 0 && y >= 0 && x < g.width && y < g.height) g.cells[static_cast<std::size_t>(y * g.width + x)] = CellState::Obstacle;
  };
  const long wall = std::max(1L, static_cast<long>(std::lround(o.wall_m / o.resolution_m)));
  for (long y = 0; y < g.height; ++y)
    for (long x = 0; x < g.width; ++x)
      if (x < wall || y < wall || x >= g.width - wall || y >= g.height - wall) set(x, y);
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> U(0, 1);
  for (int b = 0; b < o.boxes; ++b) {
    const double cx = o.size_m * (0.05 + 0.9 * U(rng)), cy = o.size_m * (0.05 + 0.9 * U(rng));
    const double hw = (o.min_side_m + (o.max_side_m - o.min_side_m) * U(rng)) / 2;
    const double hh = (o.min_side_m + (o.max_side_m - o.min_side_m) * U(rng)) / 2;
    const double a = U(rng) < 0.5 ? 0.0 : U(rng) * M_PI;  // half axis-aligned, half turned
    const double c = std::cos(a), s = std::sin(a);
    const double ext = std::hypot(hw, hh);
    for (long y = static_cast<long>((cy - ext) / o.resolution_m); y <= static_cast<long>((cy + ext) / o.resolution_m); ++y)
      for (long x = static_cast<long>((cx - ext) / o.resolution_m); x <= static_cast<long>((cx + ext) / o.resolution_m); ++x) {
        const Vec2 p = g.cellCenter(x, y) - Vec2(cx, cy);
        const double u = c * p.x() + s * p.y(), v = -s * p.x() + c * p.y();
        if (std::abs(u) <= hw && std::abs(v) <= hh) set(x, y);
      }
  }
  return g;
}

}  // namespace selfloc::exploration
