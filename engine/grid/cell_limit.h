#pragma once
// The one cap on the size of every grid and index selfloc allocates (vote grid, likelihood field,
// point-map grid, occupancy grids read from files, the localizer's Gaussian-sum array, the segment
// index). Each checks its size in doubles, before any cast to an integer and before it allocates, so
// an absurd extent, resolution or origin (1e12 m, 1e-12 m, 1e300) is a clear error instead of a hang,
// std::bad_alloc or undefined behaviour. The default bounds a grid to about 0.5-2 GB (4 to 13 bytes a
// cell); the configuration's `max_cells` (robot/config) sets it for a run.
#include <cstddef>
#include <string>

namespace selfloc {

inline constexpr std::size_t kDefaultMaxCells = std::size_t{1} << 27;  // 134,217,728 cells

// The cap in force (process-wide; kDefaultMaxCells unless setMaxCells changed it).
std::size_t maxCells();
// Throws InvalidArgument unless 1 <= cells <= 2^31.
void setMaxCells(std::size_t cells);

// Throws InvalidArgument "WHAT: W x H cells is more than max_cells = N ..." unless width and height are
// finite, non-negative and width * height <= maxCells(). `what` names the grid and its input.
void checkCells(double width, double height, const std::string& what);

}  // namespace selfloc
