#pragma once
// The measure of a transformation (paper section 4): move M2 onto M1 by T and take "the approximate
// length of the segments of M1 that match with segments of M2". A moved M2 segment matches an M1
// segment when their directions agree, it lies close to the M1 line where they overlap, and they
// overlap (the correspondence tests of section 2.4 in the form of a length).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "engine/geometry/pose2.h"
#include "engine/geometry/segment.h"

namespace selfloc {

struct MatchTestOptions {
  double max_angle = 0.0872664626;  // radians (5 degrees) between the two directions
  double max_distance = 0.15;       // metres from the M1 line, at both ends of the overlap
  double min_overlap = 0.05;        // metres of common extent along the M1 segment
  void validate() const;
};

// How one moved M2 segment relates to one M1 segment, when they pass the tests.
struct SegmentMatch {
  double overlap = 0.0;  // metres along the M1 segment
  double t_lo = 0.0, t_hi = 0.0;  // overlap interval along the M1 segment, from its end a
  double d_lo = 0.0, d_hi = 0.0;  // signed distance of the M2 segment to the M1 line at t_lo, t_hi
};

// The tests with their derived constant, built once per evaluation rather than once per segment pair
// (the evaluation kernel runs them millions of times a second).
struct SegmentTest {
  explicit SegmentTest(const MatchTestOptions& o) : options(o), sin_max_angle(std::sin(o.max_angle)) {}
  // Tests a moved M2 segment against an M1 segment; false when any test fails.
  bool operator()(const Segment& s1, const Segment& s2_moved, SegmentMatch& out) const;
  MatchTestOptions options;
  double sin_max_angle;
};

inline bool matchSegments(const Segment& s1, const Segment& s2_moved, const MatchTestOptions& options,
                          SegmentMatch& out) {
  return SegmentTest(options)(s1, s2_moved, out);
}

// A spatial index over M1's segments: a uniform grid whose cells list the segments passing within
// max_distance of them. A query returns the few M1 segments near a moved M2 segment, so that one
// evaluation costs about O(n2 * k) instead of O(n2 * n1). Below `grid_above` segments the index is a
// plain list, because walking the grid costs more than testing a dozen segments.
class SegmentIndex {
 public:
  SegmentIndex(const std::vector<Segment>& m1, double max_distance, double cell_size = 1.0,
               std::size_t grid_above = 16);

  const std::vector<Segment>& segments() const { return *m1_; }
  // Calls f(index) once for every M1 segment whose dilated cells the query segment crosses.
  // `stamp` is caller-owned scratch (size n1, any content) used to report each segment once.
  template <class F>
  void forEachNear(const Segment& q, std::vector<std::uint32_t>& stamp, std::uint32_t& epoch,
                   F&& f) const;

 private:
  long cellOf(double x, double y) const;
  const std::vector<Segment>* m1_;
  bool linear_ = false;
  double cell_, inv_cell_, x0_ = 0, y0_ = 0;  // inv_cell_ = 1 / cell_: cellOf multiplies
  long nx_ = 0, ny_ = 0;
  std::vector<std::uint32_t> start_;   // CSR: cell -> [start_[c], start_[c+1]) in items_
  std::vector<std::uint32_t> items_;
};

// Scratch for repeated evaluations on one thread (no allocation per evaluation).
struct EvaluationScratch {
  std::vector<double> matched;          // per M1 segment, metres matched so far
  std::vector<std::uint32_t> stamp;     // per M1 segment, for SegmentIndex::forEachNear
  std::uint32_t epoch = 0;
  void reset(std::size_t n1);
};

// The measure of T_1_2 (metres of M1 matched). Each M1 segment counts at most its own length.
double measureTransform(const SegmentIndex& index, const std::vector<Segment>& m2, const Pose2& T_1_2,
                        const MatchTestOptions& options, EvaluationScratch& scratch);

// The same measure without an index: every M1 segment against every M2 segment. The reference the
// indexed version is tested against.
double measureTransformBruteForce(const std::vector<Segment>& m1, const std::vector<Segment>& m2,
                                  const Pose2& T_1_2, const MatchTestOptions& options);

// ---- implementation of the template ----
template <class F>
void SegmentIndex::forEachNear(const Segment& q, std::vector<std::uint32_t>& stamp,
                               std::uint32_t& epoch, F&& f) const {
  if (linear_) {
    for (std::uint32_t s = 0; s < m1_->size(); ++s) f(s);
    return;
  }
  if (++epoch == 0) {  // wrapped: old stamps could alias
    std::fill(stamp.begin(), stamp.end(), 0u);
    epoch = 1;
  }
  // Walk the query at half-cell steps: every cell it crosses is visited (cells are dilated by
  // max_distance at build time, so the query itself needs no dilation).
  const Vec2 d = q.b - q.a;
  const int steps = 1 + static_cast<int>(d.norm() / (0.5 * cell_));
  long last = -2;
  for (int k = 0; k <= steps; ++k) {
    const Vec2 p = q.a + d * (static_cast<double>(k) / steps);
    const long c = cellOf(p.x(), p.y());
    if (c == last) continue;
    last = c;
    if (c < 0) continue;
    for (std::uint32_t it = start_[c]; it < start_[c + 1]; ++it) {
      const std::uint32_t s = items_[it];
      if (stamp[s] == epoch) continue;
      stamp[s] = epoch;
      f(s);
    }
  }
}

}  // namespace selfloc
