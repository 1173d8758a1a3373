#pragma once
// Vectorization of an occupancy grid (paper section 2.4, "vector quantization"): the walls of a grid
// map as directed segments, the form the relocalizer matches partial maps against.
// What is vectorized is the wall surface: the cell sides ("faces") between an obstacle cell and a free
// 4-neighbour, which lie exactly where the obstacle meets the space the sensor saw. Each face is
// directed with its free cell on the left (engine/geometry/segment.h), so the two sides of a thin wall
// give two segments and a side nobody saw gives none. Single unknown cells are filled first (the
// fill_* options), then the faces are traced into chains and split and merged along them
// (vectorize.cpp), rather than grown into regions, because a traced contour keeps the order of the
// surface, so corners, bumps and the two faces of a thin wall separate by themselves.
// Cost: linear in the cells plus O(f log f) in the faces f.
#include <numbers>
#include <vector>

#include "engine/grid/occupancy_grid.h"
#include "engine/geometry/segment.h"

namespace selfloc {

struct VectorizeOptions {
  // Shortest segment returned, metres. 0.3 m keeps furniture sides and short wall stubs, drops the
  // loops around single noise cells (4 faces, 0.2 m at 5 cm), the ends of thin walls and the jambs of
  // doors in walls thinner than 0.3 m. >= 0.
  double min_length = 0.3;
  // How far the wall surface may be from its segment, in CELLS (the grid's own unit, so the default
  // means the same at any resolution). A piece is cut where the surface leaves its chord by more than
  // this; neighbouring pieces are joined again while their joint line has an RMS distance of at most
  // half of it and no face farther than twice it (steps 2 and 3 in vectorize.cpp). At 1 cell a bump or notch one
  // or two cells deep in a long wall does not break it, one of four cells does. > 0.
  double max_line_distance = 1.0;
  // Largest direction difference between two neighbouring pieces that are joined, radians, beyond
  // what the quantization of a short piece explains; compared only when both pieces would be
  // segments on their own. Keeps two walls that meet at a shallow angle apart. In (0, pi].
  double max_angle_difference = 10.0 * std::numbers::pi / 180.0;
  // Fewest faces (cell sides of wall surface) behind a segment; >= 2. Matters at coarse resolutions,
  // where min_length is only a cell or two.
  int min_cells = 4;
  // Count an Unknown cell with Free cells on at least two of its four sides as Free (decided on the
  // grid as given, so it does not spread). A vote grid leaves such single cells unvoted in the steps of
  // a slanted wall's staircase (the hit margin keeps the rays that end on the wall from voting the
  // cells just in front of it free, and no other ray passes there); without this every step cuts the
  // wall's surface into pieces shorter than min_length.
  bool fill_unknown_gaps = true;
  // Count an Unknown cell as Obstacle when every cell of its 3x3 neighbourhood has an Obstacle cell in
  // ITS 3x3 neighbourhood: the morphological closing of the obstacles by a 3x3 square, applied to
  // Unknown cells only (Free cells are never changed). It joins obstacle lines across gaps of one or
  // two unknown cells (a wall of a vote grid seen in few scans) so that their surface is one chain, and
  // changes no wall that has none. Decided on the grid as given, first of the three fills (a cell it
  // makes an obstacle is not filled free).
  bool close_obstacle_gaps = true;
  // Count an Unknown cell as Free when it has an Obstacle on one side and a Free cell on the opposite
  // side (decided on the grid as given). A vote grid leaves such a seam of single unvoted cells
  // between the free space and a wall where the hit margin (VoteGridOptions::hit_margin) kept every
  // ray that ends on the wall from voting the cell in front of it; without this the wall's surface
  // touches no free cell there and its chain breaks.
  bool fill_seams = true;
  // Throws InvalidArgument unless every field is finite and in its documented domain.
  void validate() const;
};

// The wall segments of `grid` in world coordinates, each directed with its free side on the left.
// Deterministic: chains in the scan order of their first face (rows from the lowest y, cells by x),
// pieces along each chain; no face supports two segments, so there are no duplicates. An empty grid,
// or one with no obstacle cell next to a free cell, gives no segment. Throws InvalidArgument when
// grid.validate() or options.validate() does.
std::vector<Segment> vectorizeGrid(const OccupancyGrid& grid, const VectorizeOptions& options = {});

}  // namespace selfloc
