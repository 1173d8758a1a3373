#pragma once
// Corners: the landmarks of paper section 4. "A corner is an angle formed by two segments." Two
// segments form a corner when their lines cross near both of them: they meet at a vertex, or their
// extensions meet within a tolerance of both. Real scans of cluttered rooms have few segments that
// touch, so the tolerance is generous (the crossing of two walls' lines is the same point from any
// viewpoint whether or not the corner itself was seen); the refinement fixes the imprecision.
#include <optional>
#include <vector>

#include "engine/geometry/pose2.h"
#include "engine/geometry/segment.h"

namespace selfloc {

struct Corner {
  Vec2 vertex = Vec2::Zero();  // where the two lines cross
  // Directions (radians) of the two directed segments (see Segment). Sides are ordered so that side b
  // is side a turned counter-clockwise by `amplitude`: the order depends only on the walls, not on
  // where they were seen from, so a corner of M2 maps onto its counterpart in M1 in exactly one way.
  double dir_a = 0.0, dir_b = 0.0;
  double amplitude = 0.0;  // radians in (0, pi): the counter-clockwise turn from side a to side b
  int seg_a = -1, seg_b = -1;  // indices of the sides' segments in their map
  double strength = 0.0;       // metres: the shorter side's length; longer sides fix the corner better
};

struct CornerOptions {
  // The crossing may lie up to this far from each segment (metres; 0 inside it): any crossing within
  // laser range, since more usable corner pairs are worth the extra candidates.
  double vertex_tolerance = 20.0;
  // Nearly parallel lines cross far away and imprecisely: only amplitudes in this range (radians).
  double min_amplitude = 0.3490658504;  // 20 degrees
  double max_amplitude = 2.7925268032;  // 160 degrees
  void validate() const;
};

// The corner formed by segments i and j of `segments`, if they form one.
std::optional<Corner> makeCorner(const std::vector<Segment>& segments, int i, int j,
                                 const CornerOptions& options);

// Every corner of a map (all pairs of segments): the "all transformations" landmarks.
std::vector<Corner> allCorners(const std::vector<Segment>& segments, const CornerOptions& options);

// Corners of segments i, i+1 only: relies on the segments being in scan order.
std::vector<Corner> successiveCorners(const std::vector<Segment>& segments,
                                      const CornerOptions& options);

// The `limit` strongest corners (longest shorter side first; all when limit is 0), kept in their
// original order.
std::vector<Corner> strongestCorners(std::vector<Corner> corners, std::size_t limit);

// The roto-translation that brings corner c2 (of M2) onto corner c1 (of M1): vertex onto vertex and
// each side onto its counterpart. Returns T_1_2 (maps M2 coordinates into M1's frame). The rotation is
// the mean of the two sides' rotations, which halves the effect of one side's direction error.
Pose2 cornerTransform(const Corner& c1, const Corner& c2);

}  // namespace selfloc
