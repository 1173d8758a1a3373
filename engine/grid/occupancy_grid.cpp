#include "engine/grid/occupancy_grid.h"

#include <cmath>
#include <string>

#include "engine/error.h"
#include "engine/grid/cell_limit.h"

namespace selfloc {

void OccupancyGrid::validate() const {
  auto fail = [](const std::string& what) { throw InvalidArgument("occupancy grid: " + what); };
  if (!std::isfinite(resolution) || resolution <= 0.0)
    fail("resolution must be a positive number of metres, got " + std::to_string(resolution));
  if (!std::isfinite(origin.x()) || !std::isfinite(origin.y())) fail("origin must be finite");
  if (width < 0 || height < 0)
    fail("width and height must not be negative, got " + std::to_string(width) + " x " + std::to_string(height));
  // Compared in double so that an absurd width * height cannot overflow before the test.
  if (static_cast<double>(width) * static_cast<double>(height) > static_cast<double>(VoteGrid::kMaxCells))
    fail(std::to_string(width) + " x " + std::to_string(height) + " cells is more than 2^28");
  checkCells(static_cast<double>(width), static_cast<double>(height), "occupancy grid");
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  if (cells.size() != n)
    fail("holds " + std::to_string(cells.size()) + " cells, " + std::to_string(width) + " x " +
         std::to_string(height) + " needs " + std::to_string(n));
}

OccupancyGrid occupancyOf(const VoteGrid& grid) {
  OccupancyGrid out;
  out.resolution = grid.resolution();
  if (grid.empty()) return out;
  out.origin = grid.origin();
  out.width = grid.width();
  out.height = grid.height();
  out.cells.resize(static_cast<std::size_t>(out.width) * static_cast<std::size_t>(out.height));
  const CellIndex c0 = grid.firstCell();
  std::size_t i = 0;
  for (long y = 0; y < out.height; ++y)
    for (long x = 0; x < out.width; ++x) out.cells[i++] = grid.state(c0.x + x, c0.y + y);
  return out;
}

}  // namespace selfloc
