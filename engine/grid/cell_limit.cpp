#include "engine/grid/cell_limit.h"

#include <atomic>
#include <cmath>
#include <cstdio>

#include "engine/error.h"

namespace selfloc {
namespace {

std::atomic<std::size_t> g_max_cells{kDefaultMaxCells};

std::string number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

std::size_t maxCells() { return g_max_cells.load(std::memory_order_relaxed); }

void setMaxCells(std::size_t cells) {
  if (cells < 1 || cells > (std::size_t{1} << 31))
    throw InvalidArgument("max_cells must be in [1, 2^31], got " + std::to_string(cells));
  g_max_cells.store(cells, std::memory_order_relaxed);
}

void checkCells(double width, double height, const std::string& what) {
  const double cap = static_cast<double>(maxCells());
  if (!(std::isfinite(width) && std::isfinite(height) && width >= 0 && height >= 0))
    throw InvalidArgument(what + ": the grid size " + number(width) + " x " + number(height) +
                          " cells is not finite (an extent, origin or resolution out of range)");
  if (width * height > cap)
    throw InvalidArgument(what + ": " + number(width) + " x " + number(height) + " cells is more than max_cells = " +
                          std::to_string(maxCells()) + " (the extent, origin or resolution is out of range)");
}

}  // namespace selfloc
