#pragma once
// Generated maps for the planning benchmark: a square room of `size_m` with a wall around it and
// `boxes` rectangles (random size and heading, deterministic from the seed) as obstacle cells; the
// rest free. Rotated boxes give staircases, as real maps do.
#include <cstdint>

#include "engine/grid/occupancy_grid.h"

namespace selfloc::exploration {

struct GeneratedMapOptions {
  double size_m = 100.0;
  double resolution_m = 0.05;
  int boxes = 200;
  double min_side_m = 0.3, max_side_m = 3.0;
  double wall_m = 0.2;
  std::uint32_t seed = 1;
};

OccupancyGrid generatedMap(const GeneratedMapOptions& options);

}  // namespace selfloc::exploration
