#pragma once
// A plain occupancy grid: a rectangle of Free / Obstacle / Unknown cells with its place in the world.
// It is what a map looks like once the votes are counted (engine/grid/vote_grid.h) or once a map file is
// read (robot/io/map_io.h), and what the vectorizer (engine/grid/vectorize.h) turns into segments.
#include <cstddef>
#include <vector>

#include "engine/geometry/pose2.h"
#include "engine/grid/vote_grid.h"

namespace selfloc {

struct OccupancyGrid {
  double resolution = 0.05;       // metres per cell side
  Vec2 origin = Vec2::Zero();     // world coordinates of the lower-left corner of cell (0, 0)
  long width = 0, height = 0;     // cells along x and y
  std::vector<CellState> cells;   // width * height, row-major, row 0 = lowest y

  // The state of cell (x, y); Unknown outside the grid, so callers never need a bounds check.
  CellState at(long x, long y) const {
    if (x < 0 || y < 0 || x >= width || y >= height) return CellState::Unknown;
    return cells[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)];
  }
  // World coordinates of the centre of cell (x, y) (also for cells outside the grid).
  Vec2 cellCenter(long x, long y) const {
    return origin + resolution * Vec2(static_cast<double>(x) + 0.5, static_cast<double>(y) + 0.5);
  }
  bool empty() const { return width == 0 || height == 0; }
  // Throws InvalidArgument unless resolution is finite and positive, origin finite, width and height
  // non-negative with at most VoteGrid::kMaxCells cells, and cells.size() == width * height.
  void validate() const;
};

// The states of the vote grid's cells over its bounds (firstCell() .. firstCell() + (width - 1,
// height - 1)): cell (x, y) of the result is grid cell firstCell() + (x, y), and origin is
// grid.origin(). An empty vote grid gives an empty (0 x 0) grid with the vote grid's resolution.
OccupancyGrid occupancyOf(const VoteGrid& grid);

}  // namespace selfloc
