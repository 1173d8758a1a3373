#pragma once
// Least-squares refinement of a transformation on its matched segments: the winner of the candidate
// search is only as good as the two corners it came from; every matched segment pair constrains it.
#include "engine/matching/evaluation.h"

namespace selfloc {

struct RefineOptions {
  int iterations = 8;
  // Segments are re-matched at each iteration with these (looser than the scoring tests, so that a
  // candidate a few centimetres and a degree or two off still finds its pairs).
  MatchTestOptions test{0.1221730476 /* 7 deg */, 0.25, 0.05};
  double converged_translation = 1e-4;  // metres: stop when a step is smaller than this ...
  double converged_rotation = 1e-5;     // ... and this (radians)
  // Truncated Gauss-Newton: the step drops the directions of the normal matrix (rotation scaled by the
  // residual points' RMS lever arm, so the three parameters share units) whose eigenvalue is below
  // this fraction of the largest. Along a corridor the walls do not fix the position along them, and
  // the few degrees by which real walls are not parallel turn that near-null direction into steps of
  // metres: 0.001 keeps a candidate where its corners or ends put it, while larger ratios drop
  // directions the walls do fix.
  // 0: the plain step (only a singular matrix stops the refinement). Above 0 a refinement stops
  // only when no segment matches.
  double min_eigen_ratio = 0.0;
  void validate() const;
};

struct RefineResult {
  Pose2 T_1_2;
  int iterations = 0;
  std::size_t pairs = 0;  // matched segment pairs in the last iteration
  bool ok = false;        // false when the pairs did not constrain all three parameters (with
                          // min_eigen_ratio: when nothing matched)
};

// Minimises the squared distances of the overlapping parts of M2's moved segments to the lines of
// the M1 segments they match (point-to-line on both ends of each overlap, weighted by overlap length),
// by Gauss-Newton on (x, y, theta). Starts from T0; returns T0 unchanged (ok = false) when degenerate.
RefineResult refineTransform(const SegmentIndex& index, const std::vector<Segment>& m2,
                             const Pose2& T0, const RefineOptions& options,
                             EvaluationScratch& scratch);

}  // namespace selfloc
