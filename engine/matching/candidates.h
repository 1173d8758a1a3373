#pragma once
// Transformation candidates (paper section 4): "a transformation is a roto-translation that brings at
// least one angle of M2 on an equal angle of M1". The four generators of the paper differ in which
// angles (corners) they look at.
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "engine/matching/corner.h"

namespace selfloc {

enum class Generator {
  Successive,     // corners of segments i, i+1 (scan order)
  Random,         // corners of random pairs among the longest segments, widening to shorter ones
  Perpendicular,  // corners of a principal-direction segment and a normal-direction segment
  All,            // every corner
};

Generator parseGenerator(const std::string& name);  // "successive", "random", "perpendicular", "all"
std::string generatorName(Generator g);

struct GeneratorOptions {
  // A corner of M2 is tried on a corner of M1 when their amplitudes differ by less than this (radians).
  double amplitude_tolerance = 0.1745329252;  // 10 degrees
  // Orientation histogram: K buckets over [0, pi); segments within `histogram_spread` buckets of the
  // principal (normal) bucket count as principal (normal), so a direction that straddles a bucket
  // boundary is not lost.
  int histogram_buckets = 36;
  int histogram_spread = 1;
  // Random picks: the pool starts with the `random_initial_pool` longest segments and doubles each stage;
  // each stage draws `random_draws_per_segment` * pool pairs with probability proportional to the
  // product of their lengths.
  std::size_t random_initial_pool = 8;
  std::size_t random_draws_per_segment = 4;
  void validate() const;
};

// Candidates that come from no corner pair carry one of these in place of the corner indices.
inline constexpr int kPriorCandidate = -1;     // the prior and its pose grid
inline constexpr int kSegmentEndCandidate = -2;  // a segment-end pair (pairSegmentEnds)
inline constexpr int kPointVoteCandidate = -3;   // a peak of the point-pair vote (pointVoteCandidates)

struct Candidate {
  Pose2 T_1_2;                    // maps M2 coordinates into M1's frame
  int corner1 = kPriorCandidate;  // index into M1's corner list, or one of the markers above
  int corner2 = kPriorCandidate;  // index into M2's corner list, or the same marker
};

// The orientation histogram of section 4: bucket k holds the segments with orientation in
// [k pi/K, (k+1) pi/K); its value is the sum of their lengths.
struct OrientationHistogram {
  std::vector<double> length;                 // per bucket, metres
  std::vector<std::vector<int>> segments;     // per bucket, segment indices
  int principal = 0;                          // bucket of maximum length
  int normal() const { return (principal + static_cast<int>(length.size()) / 2) % static_cast<int>(length.size()); }
};
OrientationHistogram orientationHistogram(const std::vector<Segment>& segments, int buckets);

// Corners that the perpendicular generator looks at (successive and all: corner.h).
std::vector<Corner> perpendicularGeneratorCorners(const std::vector<Segment>& segments,
                                                  const CornerOptions& corners,
                                                  const GeneratorOptions& options);

// One stage of the random generator: corners among the `pool` longest segments, drawn with rng.
std::vector<Corner> randomGeneratorCorners(const std::vector<Segment>& segments, std::size_t pool,
                                           const CornerOptions& corners,
                                           const GeneratorOptions& options, std::mt19937& rng);

// Union of corner lists without repeating a segment pair (first occurrence kept, order preserved).
std::vector<Corner> mergeCorners(const std::vector<std::vector<Corner>>& lists);

// Every pairing of a corner of M1 with a corner of M2 of similar amplitude, in (corner1, corner2)
// order, appended to `out`.
void pairCorners(const std::vector<Corner>& corners1, const std::vector<Corner>& corners2,
                 double amplitude_tolerance, std::vector<Candidate>& out);

// Segment ends as virtual corners: the end of a directed segment with the segment as its one side.
// "A transformation is a roto-translation that brings at least one angle of M2 on an equal angle of M1"
// (section 4) needs two walls that cross; a corridor shows only parallel walls, whose lines fix the
// rotation and the offset across them but not the position along them. Where a wall stops or jogs (a
// door frame, a recess, a pillar), the end of its segment is a point the other scan sees too: the
// candidate turns segment j of M2 onto the direction of segment i of M1 and puts j's start on i's start
// (and, as a second candidate, end on end). Only segments at least `min_length` long (their direction
// is precise), and at most the `max_segments` longest of each map (0: all), in index order; candidates
// in (i, j, start then end) order, corner1 = corner2 = kSegmentEndCandidate, appended to `out`.
void pairSegmentEnds(const std::vector<Segment>& segments1, const std::vector<Segment>& segments2,
                     double min_length, std::size_t max_segments, std::vector<Candidate>& out);

// Rotations that bring a long segment of M2 onto the direction of a long segment of M1 (directed
// segments: one rotation per pair), clustered: each pair of segments at least `min_length` long,
// among the `max_segments` longest of each map (0: all), votes its shorter length into a histogram of
// `bin` radians; the `count` strongest local maxima (summed with their two neighbouring bins, at least
// three bins apart) come out as the length-weighted mean rotation of their three bins, strongest
// first (ties: lower bin). Two views of one room share walls, so the true rotation is among the few
// directions most wall length agrees on, even where no two walls cross (no corner) or the shared
// walls' ends differ (no segment-end match).
std::vector<double> rotationHypotheses(const std::vector<Segment>& segments1,
                                       const std::vector<Segment>& segments2, double min_length,
                                       std::size_t max_segments, double bin, std::size_t count);

// Appends `theta` to `rotations` unless one of them lies within `bin` of it (angles wrapped).
void addRotation(std::vector<double>& rotations, double theta, double bin);

struct PointVoteOptions {
  // Metres: translations within +-window on x and y are voted on (the integration's window search
  // spans 3.5 m too: a step without odometry moves up to 3 m).
  double window = 3.5;
  double cell = 0.1;         // metres: vote cell, and the cell M1's points are thinned to
  std::size_t per_rotation = 10;  // best peaks kept per rotation ...
  double nms_translation = 0.3;   // ... at least this far apart (metres)
  void validate() const;     // throws InvalidArgument
};

// A correlative search by voting (Hough transform of point pairs): for each rotation, every pair of a
// point of M1 (thinned to one per `cell` square, so a dense patch near the sensor does not outvote
// the rest) and a point of M2 votes for the translation that puts the one on the other; a cell's
// 3x3 sum counts the pairs that agree within about a cell, i.e. the correlation of the two point
// sets at that translation. Costs O(n1 n2) per rotation instead of O(cells n2) for a scan over the
// window. The `per_rotation` best local maxima of the sums of each rotation, each at least
// `nms_translation` from a better one, are appended to `out` (marker kPointVoteCandidate) at the
// vote-weighted centroid of their 3x3 cells, with their sum in `votes`, in rotation order then sum
// descending (ties: lower row, then column). Deterministic; throws InvalidArgument for bad options.
void pointVoteCandidates(const std::vector<Vec2>& points1, const std::vector<Vec2>& points2,
                         const std::vector<double>& rotations, const PointVoteOptions& options,
                         std::vector<Candidate>& out, std::vector<double>& votes);

}  // namespace selfloc
