#pragma once
// Integration of two partial maps (paper section 4): generate candidate transformations from corners,
// evaluate every candidate in parallel, refine the best few by least squares and keep the best.
// The result is identical at every thread count: the reduction orders candidates by (measure
// descending, candidate index ascending), a total order, so any split of the work gives the same winner.
#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/task_arena.h>

#include "engine/matching/candidates.h"
#include "engine/geometry/partial_map.h"
#include "engine/points/point_refinement.h"
#include "engine/error.h"
#include "engine/matching/evaluation.h"
#include "engine/matching/refinement.h"


namespace selfloc {

// Which corners the matcher looks at: one generator or the union of several.
struct Method {
  std::vector<Generator> generators{Generator::All};
  static Method parse(const std::string& text);  // "all", "successive+perpendicular", ...
  std::string name() const;
};

// A prior on T_1_2 (e.g. from odometry): only corner candidates within the gate are evaluated, and a
// regular grid of poses around the prior is added to them, so that a prior a few decimetres off still
// has a candidate close enough for the refinement to converge where no corner pair does.
struct Prior {
  Pose2 T_1_2;
  double max_translation = 0.6;       // metres
  double max_rotation = 0.2617993878; // radians (15 degrees)
  double grid_translation = 0.3;      // metres: grid half-extent on x and y ...
  double grid_translation_step = 0.1; // ... and spacing
  double grid_rotation = 0.1745329252;      // radians (10 degrees): half-extent on theta ...
  double grid_rotation_step = 0.0436332313; // ... and spacing (2.5 degrees)
  // The refined candidates lose this many metres of measure per metre (and per radian) they end up
  // from the prior: nothing where the scene decides, the tie-break where it does not.
  double weight = 0.5;
};

struct MatcherOptions {
  Method method;
  CornerOptions corners;
  GeneratorOptions generators;
  MatchTestOptions test;     // the measure's segment tests, for ranking the raw candidates
  RefineOptions refine;
  // The refined candidates are compared with tighter tests: a refined true match fits to a few
  // centimetres, while a wrong one that looked as good at the ranking tolerance does not.
  MatchTestOptions final_test{0.0523598776 /* 3 deg */, 0.06, 0.05};
  // ... and lose `free_space_weight` metres per metre of either map's segments that the move puts
  // deeper than `free_space_margin` into the space the other map's sensor saw empty (when the maps
  // carry their free space).
  double free_space_weight = 1.0;
  double free_space_margin = 0.3;  // metres
  double free_space_step = 0.1;    // metres between samples along a segment
  // The winner is polished on the raw points behind the maps (their free space), when both have them;
  // the polished pose is kept only if it stays within `point_refine_max_shift` of the segment pose
  // (metres, and the same number in radians / 10), so points cannot drag a match to another basin.
  bool point_refine = true;
  PointRefineOptions point_refinement;
  double point_refine_max_shift = 0.3;
  // Without a prior the polish runs with `prior_free_polish` instead (its normal_neighbour_distance
  // aside: the points are built with point_refinement's) and may move the winner by up to
  // `prior_free_polish_max_shift` (metres, and radians / 10). The segments leave a corridor's position
  // along its walls a few decimetres off, and a plain least-squares polish slides along them to where
  // door frames and clutter agree less: a Huber kernel (scale in metres) keeps the returns only one
  // scan saw from pulling it, and gates (metres) held until the step stops let the clutter pull it the
  // rest of the way.
  PointRefineOptions prior_free_polish = [] {
    PointRefineOptions o;
    o.iterations = 60;
    o.max_distance_start = 0.6;
    o.max_distance_mid = 0.3;
    o.max_distance_end = 0.1;
    o.huber_scale = 0.08;
    return o;
  }();
  double prior_free_polish_max_shift = 0.4;
  // With a prior, the prior polished on the points competes with the segment winner; the one with
  // more points of M2 within this distance (metres) of a point of M1 wins.
  double point_inlier_distance = 0.05;
  // At most this many corners per map (0: all), the strongest (longest shorter side) first: the
  // candidate count grows with the product of the two maps' corner counts, and a 360-ray scan of a
  // cluttered room has hundreds of weak corners.
  std::size_t max_corners = 60;
  std::size_t refine_top = 8;  // distinct best candidates refined (after non-maximum suppression)
  // Without a prior (the paper's setting: nothing is known of the motion between the two maps). Most
  // failures there are pairs whose matched walls are all parallel (corridors: no corner), where the
  // refinement slides candidates along the walls; these options add candidates and scores that do not
  // depend on corners. The prior path uses none of them.
  // - Segment ends as virtual corners (candidates.h, pairSegmentEnds) ...
  bool segment_ends = true;
  double segment_end_min_length = 0.3;       // metres
  std::size_t segment_end_max_segments = 8;  // the longest of each map
  // ... of which this many distinct ones are refined besides the `refine_top` corner ones: they would
  // otherwise crowd out the corner solutions, as a long wall laid on a long wall measures well.
  std::size_t segment_end_refine = 4;
  // ... chosen by their measure plus `segment_end_point_weight` metres per return of M2 (every
  // `segment_end_point_stride`-th ray, each counting for the stride) within `point_score_distance` of
  // a return of M1: along a corridor the ends give many shifts of equal measure, and the returns tell
  // them apart before any is refined.
  double segment_end_point_weight = 0.05;
  std::size_t segment_end_point_stride = 4;
  // - Screening: with more than `prefilter_keep` candidates, all are first measured with only the
  //   `prefilter_segments` longest segments of M2 and the best `prefilter_keep` measured in full
  //   (the measure costs O(n2) per candidate; 0 segments: no screening).
  std::size_t prefilter_segments = 8;
  std::size_t prefilter_keep = 64;
  // - The refinement drops the directions the matches do not constrain (refinement.h).
  double refine_min_eigen_ratio = 0.001;
  // - The refined candidates gain `point_score_weight` metres per return of M2 that agrees with M1,
  //   and lose `point_conflict_weight` metres per return of either scan (every
  //   `point_conflict_stride`-th ray) moved deeper than `free_space_margin` into the other's free
  //   space (when both maps carry their returns): along a corridor the segments match equally well
  //   at every shift, the clutter they drop does not.
  double point_score_weight = 0.05;
  double point_score_distance = 0.1;
  //   A return agrees when it lies within point_score_distance (metres) of the surface M1 saw there:
  //   the line through M1's nearest return within `point_score_gate` metres, seen from the same side
  //   (surfaceInliers); 0 counts any return of M1 within point_score_distance, either side. The line
  //   is needed because walls sampled more sparsely than twice point_score_distance otherwise agree
  //   best where M2's samples happen to fall on M1's, which in a corridor is often at no true shift.
  double point_score_gate = 0.3;
  double point_conflict_weight = 0.2;
  std::size_t point_conflict_stride = 4;
  // - A correlative search on the returns (candidates.h, pointVoteCandidates) at the rotations most
  //   wall length agrees on: where the shared walls are all parallel or only one is shared, no corner
  //   and no segment end lands near the truth, but the clutter the two scans share still correlates
  //   there. It runs only when the refined winner scores below `point_vote_below` times a perfect
  //   overlap (the shorter map's length plus point_score_weight per return of the smaller scan), or a
  //   rival away from it (nms_*) scores within `point_vote_ambiguity` times that, so most pairs pay
  //   nothing for it. Each rotation's best peaks are ranked by the point part of the score (on every
  //   `point_vote_stride`-th return of M2) and the `point_vote_refine` best are refined and scored as
  //   the other candidates.
  bool point_vote = true;
  double point_vote_below = 0.5;
  double point_vote_ambiguity = 0.02;
  std::size_t point_vote_rotations = 6;
  double point_vote_bin = 0.0349065850;  // radians (2 degrees)
  std::size_t point_vote_stride = 4;
  PointVoteOptions point_vote_search;
  std::size_t point_vote_refine = 6;
  double nms_translation = 0.3;        // metres: candidates closer than this and ...
  double nms_rotation = 0.0872664626;  // ... this (radians) to a better one are the same solution
  // Random generator: stop widening once the best measure reaches this fraction of the shorter map.
  double random_good_fraction = 0.5;
  unsigned random_seed = 42;
  int threads = 0;  // 0: all cores (oneTBB default); the matcher owns its task_arena
  void validate() const;
};

struct MatchResult {
  Pose2 T_1_2;              // pose of M2's frame in M1's frame (maps M2 points into M1)
  double measure = 0.0;     // metres of M1 matched by M2 moved by T_1_2 (under final_test)
  double conflict = 0.0;    // metres of segments moved into the other map's free space
  double measure_fraction = 0.0;  // measure / min(total length of M1, total length of M2)
  bool found = false;       // false when no candidate matched anything (T_1_2 is then the prior or identity)
  std::size_t corners1 = 0, corners2 = 0;
  std::size_t candidates_generated = 0;
  std::size_t candidates_evaluated = 0;
  std::size_t candidates_refined = 0;
};

// One scored candidate.
struct ScoredCandidate {
  double measure = 0.0;
  std::size_t index = 0;  // position in the candidate list
};

class Matcher {
 public:
  explicit Matcher(MatcherOptions options = {});
  ~Matcher();
  Matcher(Matcher&&) noexcept;
  Matcher& operator=(Matcher&&) noexcept;

  const MatcherOptions& options() const { return options_; }
  int threads() const;

  // Integrates M2 onto M1: returns T_1_2 and how much work was done.
  MatchResult match(const PartialMap& m1, const PartialMap& m2,
                    const std::optional<Prior>& prior = std::nullopt) const;

  // The evaluation kernel: scores every candidate (in the matcher's arena) and returns the best `top`
  // ordered by (measure desc, index asc). Exposed for benchmarks and the serial-equality tests.
  std::vector<ScoredCandidate> evaluate(const SegmentIndex& index, const std::vector<Segment>& m2,
                                        std::span<const Candidate> candidates,
                                        std::size_t top) const;

 private:
  MatcherOptions options_;
  std::unique_ptr<tbb::task_arena> arena_;
  // Per-thread evaluation scratch, kept across calls so a match allocates nothing per candidate.
  // Thread-safe: each thread only touches its own element.
  std::unique_ptr<tbb::enumerable_thread_specific<EvaluationScratch>> scratch_;
};

// The serial reference of Matcher::evaluate.
std::vector<ScoredCandidate> evaluateSerial(const SegmentIndex& index, const std::vector<Segment>& m2,
                                            std::span<const Candidate> candidates,
                                            const MatchTestOptions& test, std::size_t top);

}  // namespace selfloc
