#pragma once
// The global segment map: every scan's segments placed at its pose, with the pieces of one
// wall merged into one segment. A wall seen from a hundred poses is a hundred overlapping, slightly
// different segments; the map a robot relocalizes in (and a person reads) wants one line per wall.
#include <cstddef>
#include <vector>

#include "engine/geometry/segment.h"

namespace selfloc {

struct SegmentMergeOptions {
  // Directions (directed, see Segment) within this angle may merge; opposite directions never do:
  // they are the two faces of a wall.
  double max_angle = 0.0872664626;  // radians (5 degrees)
  // Perpendicular distance of the shorter segment's ends to the longer one's line, and of every
  // member's ends to the line fitted to a cluster. The longer line is the better-determined one: a
  // 20 m wall's far end is 0.35 m off the line of a 0.5 m piece seen 1 degree askew, so testing the
  // longer's ends against the shorter's line would keep every short view of a long wall apart.
  double max_distance = 0.08;  // metres
  // Gap along the (longer's) line between the two extents; overlapping segments have none.
  double max_gap = 0.2;  // metres
  // Merged segments made of fewer input segments than this are dropped (1: keep all). A wall seen in
  // several scans has many members; a person walking by, seen once, has one.
  std::size_t min_support = 1;
  // Merging repeats on its own output until a round merges nothing; this bounds the rounds (a round
  // that still merges at the bound leaves the rest unmerged).
  int max_rounds = 16;
  void validate() const;  // throws InvalidArgument
};

struct SegmentMergeResult {
  std::vector<Segment> segments;      // merged, world frame, longest first (ties by coordinates)
  std::vector<std::size_t> support;   // per merged segment: the input segments it was merged from
  int rounds = 0;                     // merging rounds run (the last one merged nothing, unless capped)
  std::size_t pairs_tested = 0;       // candidate pairs the grid let through to the full test, all rounds
};

// Merges `segments` (one frame, e.g. every scan's segments placed at its pose) into one segment per
// surface. Two segments are linked when their directions agree within max_angle, the shorter one's
// ends lie within max_distance of the longer one's line and their extents along that line overlap or
// leave a gap of at most max_gap. Linked segments form clusters (transitively: A-B and B-C put A, B, C
// together), found by union-find over the candidate pairs of a grid (cells of about 0.5 m, keyed also
// by a direction bin), so the cost is about linear in the input, not quadratic. Each cluster becomes
// the length-weighted total-least-squares line of its members (each member a uniform mass along its
// extent), directed like its members, with endpoints the extreme projections of their ends. A cluster
// whose members do not all lie within max_distance and max_angle of that line (a chain bending along
// a curved wall, or drifting across parallel walls) is split greedily instead: longest member first,
// each member joining the first part whose line it is linked to. The merged segments are merged again
// until a round merges nothing.
// Deterministic and independent of the input order: the input is put in a canonical order first
// (longest first, then by coordinates) and nothing depends on hashing. Segments shorter than 1e-9 m
// carry no direction and are ignored. Throws InvalidArgument for bad options or a coordinate that is
// not finite or beyond 1e9 m.
SegmentMergeResult mergeSegmentsWithSupport(const std::vector<Segment>& segments,
                                            const SegmentMergeOptions& options = {});

// mergeSegmentsWithSupport(...).segments.
std::vector<Segment> mergeSegments(const std::vector<Segment>& segments,
                                   const SegmentMergeOptions& options = {});

// The link test above, for one pair (symmetric). Exposed for tests and tools.
bool segmentsMergeable(const Segment& s1, const Segment& s2, const SegmentMergeOptions& options = {});

}  // namespace selfloc
