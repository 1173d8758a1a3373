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

#include "engine/candidates.h"
#include "engine/partial_map.h"
#include "engine/point_refinement.h"
#include "engine/error.h"
#include "engine/evaluation.h"
#include "engine/refinement.h"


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
  // With a prior, the prior polished on the points competes with the segment winner; the one with
  // more points of M2 within this distance (metres) of a point of M1 wins.
  double point_inlier_distance = 0.05;
  // At most this many corners per map (0: all), the strongest (longest shorter side) first: the
  // candidate count grows with the product of the two maps' corner counts, and a 360-ray scan of a
  // cluttered room has hundreds of weak corners.
  std::size_t max_corners = 60;
  std::size_t refine_top = 8;  // distinct best candidates refined (after non-maximum suppression)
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
