#pragma once
// Obstacles grown by half the robot's width (paper section 2.3), as a union of convex pieces.
//
// The Minkowski sum of a polygon P with a disc of radius r is P together with, for every side, the
// rectangle r deep on its free side and, for every convex corner, the sector of the disc between the
// two sides' normals: a point within r of P is nearest to a side's interior (then it is in that side's
// rectangle) or to a convex corner (then in its sector). P itself is left out: the band of
// rectangles and sectors closes around it, so no path from free space reaches its inside without
// crossing the band. Each sector is the polygon circumscribed to its arc (GrowOptions::
// max_arc_step_rad), so the pieces hold the exact sum; the rectangles are exact.
//
// Only the vertices of the sectors' arcs can be corners of a shortest path: everything else on the
// boundary of the union is a straight side, a tangent join or a notch where two pieces cross.
#include <cstddef>
#include <vector>

#include "engine/planning/obstacle_polygons.h"
#include "engine/planning/planning_options.h"
#include "engine/geometry/pose2.h"

namespace selfloc::planning {

// A convex polygon, counter-clockwise, with its sides as half-planes: a point is inside when
// normal[i].dot(x) > offset[i] for every side (normals point inwards, unit length).
struct ConvexPiece {
  std::vector<Vec2> points;
  std::vector<Vec2> normal;
  std::vector<double> offset;
  Vec2 lo = Vec2::Zero(), hi = Vec2::Zero();  // bounding box
  // Builds the half-planes and the box; throws InvalidArgument unless the points are a convex
  // counter-clockwise polygon of at least 3 distinct points.
  static ConvexPiece fromPoints(std::vector<Vec2> points);
  // How deep x lies inside (metres): the smallest distance to a side, negative outside.
  double depth(const Vec2& x) const;
};

// A candidate corner of a path: an arc vertex of a sector, with its neighbours on that sector's
// outline (the two sides that meet at it), which decide the lines that are tangent there.
struct GrownVertex {
  Vec2 p = Vec2::Zero();
  Vec2 prev = Vec2::Zero(), next = Vec2::Zero();
  std::size_t piece = 0;  // index of its sector in GrownObstacles::pieces
};

struct GrownObstacles {
  double radius_m = 0.0;
  std::vector<ConvexPiece> pieces;
  std::vector<GrownVertex> vertices;
};

// Grows the rings (obstacle on the left) by robot_width_m / 2. Throws InvalidArgument for bad
// options or a non-finite ring point.
GrownObstacles growObstacles(const std::vector<Ring>& rings, const GrowOptions& options);

// Appends b's pieces and vertices to a (vertex piece indices shifted).
void append(GrownObstacles& a, const GrownObstacles& b);

}  // namespace selfloc::planning
