#pragma once
// Vectorization of an occupancy grid (paper section 2.4, "vector quantization"): the walls of a grid
// map as directed segments, the form the relocalizer matches partial maps against.
//
// What is vectorized is the wall SURFACE: the cell sides between an obstacle cell and a free
// 4-neighbour ("faces"). A face lies exactly where the obstacle meets the space the sensor saw, so the
// segments do too (not half a cell behind it, on the obstacle cells' centres). Each face is directed
// with its free cell on the left, the engine's convention (engine/segment.h); the two sides of a thin
// wall are two sets of faces of opposite direction, hence two segments. Obstacle cells that touch only
// unknown cells give nothing: nobody saw that side of them (but see fill_unknown_gaps below for the
// single unvoted cells a vote grid leaves in front of slanted walls).
//
// Before tracing, single unknown cells are filled in (fill_unknown_gaps, close_obstacle_gaps,
// fill_seams below): the gaps a vote grid leaves in and in front of walls it saw in few scans.
// Method (a split-and-merge along traced contours; chosen over region growing on PCA directions
// because a traced contour keeps the order of the surface, so corners, bumps and the two faces of a
// thin wall separate by themselves, and every step is (near) linear in the faces):
//   1. Faces are linked into chains: the successor of a face is the face that continues the same
//      obstacle surface at its end vertex. Where two obstacle cells touch only at a corner the surface
//      follows the obstacle around that corner (obstacles are 8-connected), so a staircase wall at
//      any angle is one chain. Chains end where the surface runs into unknown cells; around an
//      obstacle or a room they close. Chains too small to hold a segment are skipped here.
//   2. Each chain is split recursively at the face whose midpoint is farthest from the chord of the
//      midpoints, while that is more than max_line_distance (a closed chain first at the face
//      farthest from its start). Midpoints sample the wall surface: on a straight wall at any angle
//      they lie within half a cell of it, so a clean wall is never cut.
//   3. Neighbouring pieces are merged again (also across the start of a closed chain) while the
//      total-least-squares line of their face midpoints fits them as a wall fits its own: RMS distance
//      at most max_line_distance / 2 (a clean wall: 0.29 cell), no face farther than
//      2 * max_line_distance (a bump or notch a cell or two deep is absorbed), and, between two pieces
//      that would each be a segment on their own, directions within max_angle_difference plus what the
//      quantization of a short piece explains (atan(1 / length in cells) each).
//   4. The cut between two neighbouring pieces is moved by up to three faces to where the faces
//      around it fit their own piece's line best; each piece's line is fitted again to its face
//      midpoints and its ends are the projections of its first and last vertex. Two kept pieces that
//      meet at more than 30 degrees, with at most 3 * min_cells faces of dropped pieces between them,
//      end at the crossing of their lines when it is within 2 cells of the chain between them: the
//      corner of a rotated room is where its walls meet, not on the staircase.
//   5. Pieces shorter than min_length or with fewer than min_cells faces are dropped.
// Accuracy on rendered rooms (tests/engine/vectorize_test.cpp): directions within 2 degrees and ends
// within 1.5 cells of the true walls at any angle, with specks, holes and bumps; aligned walls exact.
// On the map `selfloc integrate` builds from data/office.log (403 x 243 cells): 59 segments, 98% of
// their length within 7.5 cm of the floor plan's walls, in 0.3 ms (measured before the vote grid's
// surface links and the fills below; on the grid of that log at its reference poses they give 58
// segments instead of 64, 99.9% of their length within 7.5 cm of the plan either way). The segments
// sit a median 4.9 cm (one cell) on the free side of the true walls there: range noise makes the cell
// in front of a wall an obstacle too, so that is where the grid's obstacle/free boundary is (on P2's
// map of aces and intel: 3.2 and 3.8 cm in front of the merged segment map's walls).
// Cost: linear in the cells plus O(f log f) in the faces f of a map. Measured on one core of the
// project's machine (AMD EPYC, Release, other builds running): 4.3 ms for a 40 m x 40 m grid at 5 cm
// (640k cells, an office of 100 rooms with doors, slanted cabinets and noise, 1,162 segments, 1,439 m;
// 3.2 ms and 1,467 segments of 1,354 m before the closing and the seams, when the noise's unknown cells
// cut the walls); 70-90 ms for the worst case tried, 640k cells of 50% salt-and-pepper noise (measured
// before the fills).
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
  // half of it and no face farther than twice it (steps 2 and 3 above). At 1 cell a bump or notch one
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
  // wall's surface into pieces shorter than min_length. On the simulated office log it recovers the
  // 5 m slanted wall as one segment instead of two short ones.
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
  // touches no free cell there and its chain breaks. On the P2 map of aces (protocol P2's vote grid)
  // the closing and the seams together raise the part of the merged segment map's walls that the
  // vectorized segments cover within 0.1 m from 42% to 57% (the seams alone 55%, the closing alone 50%).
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
