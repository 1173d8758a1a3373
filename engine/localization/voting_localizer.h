#pragma once
// Self-localization in a complete map by hypothesis voting (paper section 2.4). A robot that knows the
// map and not where it is matches the corners of its partial map against the corners of the complete
// map: every pair of similar amplitude is a hypothesis of where the robot is, weighted by eq. 11. A
// Gaussian as high as the weight is placed at each hypothesised position and all are summed on an
// (x, y) array; each hypothesis climbs to its local maximum, the orientation comes from the hypotheses
// that reached it, and every local maximum is then re-voted. The paper re-votes by the segment pairs a
// maximum makes match (eq. 12); that vote is computed and reported here, but the decision is taken on
// the map's likelihood field (how much of the partial map lies on walls facing the same way, less the
// rays that see through a wall), which picked the right place more often on every shared log (README,
// P2). The best wins; the runner-up's score says how sure the answer is.
//
// Parallel (oneTBB, the localizer's own task_arena): the summation over bands of rows, the climbing
// over hypotheses and the re-vote over maxima. Each cell adds its Gaussians in a fixed order and
// every choice is made by a total order, so the result is identical at every thread count.
#include <cstddef>
#include <memory>
#include <vector>

#include <tbb/task_arena.h>

#include "engine/matching/corner.h"
#include "engine/matching/evaluation.h"
#include "engine/grid/likelihood_field.h"
#include "engine/geometry/partial_map.h"
#include "engine/matching/refinement.h"

namespace selfloc {

// What decides among the re-voted candidates: the map's likelihood field (the default: it picked the
// right place more often on every shared log, README P2), or the paper's own vote, the sum of eq. 12
// over the segment pairs a candidate makes match.
enum class LocalizerDecision { Likelihood, SegmentVote };

struct LocalizerOptions {
  // Corners of the complete map are walls that meet: their lines must cross within this of both
  // segments (metres). Corners of the partial map may be virtual (a crossing out of sight, as in
  // section 4), since the complete map holds the walls that really meet there.
  CornerOptions map_corners{1.5, 0.3490658504, 2.7925268032};
  CornerOptions partial_corners{20.0, 0.3490658504, 2.7925268032};
  // "Each local angle is matched against all possible global angles": pairs whose amplitudes differ
  // by more than this (radians) are not a hypothesis (their eq. 11 weight would be near its floor).
  double max_amplitude_difference = 0.1745329252;  // 10 degrees
  std::size_t max_partial_corners = 60;  // the strongest corners of the partial map (0: all)
  // Eq. 11: weight = hypothesis_weight * exp(-|amplitude1 - amplitude2| [deg] / 180).
  double hypothesis_weight = 10.0;
  // The array: cell side (metres) and the Gaussian's standard deviation (metres), truncated at
  // `gaussian_cutoff` standard deviations. The array covers the map's bounds plus `margin`. Each
  // Gaussian is centred on its hypothesis' cell.
  double cell = 0.1;
  double sigma = 0.2;
  double gaussian_cutoff = 3.0;
  double margin = 1.0;
  // Local maxima re-voted (the highest first), and orientation clusters tried per maximum: the
  // hypotheses reaching one maximum can disagree on the heading (a corridor seen both ways).
  std::size_t max_maxima = 0;                // 0: all
  std::size_t orientations_per_maximum = 0;  // 0: every member's own heading
  // Ranking before the re-vote: every (maximum, heading) is scored on the map's likelihood field with
  // the partial map's segments sampled every `coarse_step` metres; the best `refine_top` are refined
  // and re-voted, and scored again with samples every `fine_step`.
  LikelihoodFieldOptions coarse_field{0.05, 0.25, 0.6, 0.5235987756};
  LikelihoodFieldOptions field;
  double coarse_step = 0.25;
  std::size_t max_coarse_samples = 64;  // evenly thinned beyond this (0: keep all)
  // Screening before the coarse ranking: every start is first scored on this many samples, and only
  // those reaching `screen_fraction` of the best screened score are scored on all coarse samples.
  std::size_t screen_samples = 8;  // 0: no screening
  double screen_fraction = 0.5;
  double fine_step = 0.05;
  std::size_t refine_top = 20;
  // The refined candidates are scored by likelihood minus conflict_weight times the fraction of the
  // partial map's rays (every conflict_ray_stride-th) that cross a map wall more than conflict_margin
  // metres from both their ends (when the partial map carries its free space).
  double conflict_weight = 0.3;
  double conflict_margin = 0.3;
  std::size_t conflict_ray_stride = 4;
  double orientation_bin = 0.0872664626;  // radians (5 degrees): histogram of headings at a maximum
  // Each candidate is refined on the segments it matches before it is re-voted, first with wide
  // gates, then with tight ones, and also with the tight ones alone from its start; the refined pose
  // the likelihood field scores best is kept.
  RefineOptions refine{12, MatchTestOptions{0.1745329252 /* 10 deg */, 0.3, 0.05}, 1e-4, 1e-5};
  RefineOptions refine_tight{8, MatchTestOptions{0.0872664626 /* 5 deg */, 0.1, 0.05}, 1e-4, 1e-5};
  // Eq. 12, per pair of matching segments: K * exp(-|angle1 - angle2| [deg] / K1) *
  // exp(-max_distance / K2), when the angle differs by less than `pair_max_angle`, the centroids are
  // nearer than half the longer segment and the maximum distance is below `pair_max_distance`.
  double K = 10.0;
  double K1 = 180.0;   // degrees
  double K2 = 0.1;     // metres
  double pair_max_angle = 0.0872664626;  // radians (5 degrees)
  double pair_max_distance = 0.2;        // metres
  // Two candidates nearer than this (metres, and radians) are the same answer: the runner-up is the
  // best candidate farther than this from the winner.
  double distinct_translation = 0.5;
  double distinct_rotation = 0.1745329252;  // 10 degrees
  LocalizerDecision decide = LocalizerDecision::Likelihood;
  int threads = 0;  // 0: all cores (oneTBB default)
  void validate() const;
};

// One corner pair: where the partial map's frame lies in the complete map if the two corners are the
// same, and how much the pair is believed (eq. 11).
struct Hypothesis {
  Pose2 pose;          // T_map_partial
  double weight = 0.0;
  int map_corner = -1, partial_corner = -1;
};

// The array over the map: cell (ix, iy) covers [origin + ix * cell, + cell) x [.. iy ..).
struct SurfaceGrid {
  Vec2 origin = Vec2::Zero();
  double cell = 0.1;
  long width = 0, height = 0;
  long cellOf(const Vec2& p) const;  // -1 outside
  Vec2 center(long index) const;
};

struct Surface {
  SurfaceGrid grid;
  std::vector<double> value;  // row-major, width * height
};

// A local maximum of the surface and what the re-vote made of it.
struct LocalMaximum {
  long cell = -1;
  double height = 0.0;               // surface value at the maximum
  std::vector<std::size_t> members;  // hypotheses that climbed to it, ascending
};

struct LocalizationCandidate {
  Pose2 pose;              // T_map_partial after refinement
  double height = 0.0;     // surface value of its maximum
  double segment_vote = 0.0;  // sum of eq. 12 over the matching segment pairs
  double coarse = 0.0;        // likelihood-field score before refinement (coarse samples)
  double likelihood = 0.0;    // after refinement, fine samples, per metre of partial map
  double conflict = 0.0;      // fraction of the partial map's rays that pass through a map wall
  double score = 0.0;      // what decides: likelihood - conflict_weight * conflict, or segment_vote
  std::size_t pairs = 0;   // matching segment pairs
};

struct LocalizationResult {
  bool found = false;      // false when no hypothesis exists (no corners of similar amplitude)
  Pose2 pose;              // T_map_partial: the partial map's frame (the robot) in the map
  double score = 0.0;
  double runner_up_score = 0.0;  // best candidate distinct from the winner (0 when none)
  Pose2 runner_up;
  // 1 - runner_up / score in [0, 1]: 0 when two places explain the partial map equally well (a
  // symmetric room), near 1 when one place stands out.
  double confidence = 0.0;
  std::size_t partial_corners = 0, hypotheses = 0, maxima = 0, candidates = 0;
};

// Eq. 11 hypotheses of every partial corner against every map corner of similar amplitude.
// `map_corners` must be sorted by amplitude (ascending): similar amplitudes are then a contiguous
// range found by binary search, so corners that cannot match are never compared.
std::vector<Hypothesis> cornerHypotheses(const std::vector<Corner>& map_corners,
                                         const std::vector<Corner>& partial_corners,
                                         const LocalizerOptions& options);

// The summed Gaussians on `grid`, in the current task arena (bands of rows in parallel).
Surface sumGaussians(const std::vector<Hypothesis>& hypotheses, const SurfaceGrid& grid,
                     const LocalizerOptions& options);

// Hill climbing from each hypothesis' cell to the neighbouring cell of greatest value until none is
// greater, in the current task arena. Returns the local maxima, highest first (ties by cell index).
std::vector<LocalMaximum> climbToMaxima(const Surface& surface,
                                        const std::vector<Hypothesis>& hypotheses);

// Eq. 12 summed over the segment pairs that match when `partial` is moved by T_map_partial.
double segmentVote(const SegmentIndex& map, const std::vector<Segment>& partial,
                   const Pose2& T_map_partial, const LocalizerOptions& options,
                   EvaluationScratch& scratch, std::size_t* pairs = nullptr);

class VotingLocalizer {
 public:
  // `map_segments`: the complete map, directed segments in the world frame (the seen side on the
  // left). Throws InvalidArgument on bad options or a map with no corner.
  explicit VotingLocalizer(std::vector<Segment> map_segments, LocalizerOptions options = {});
  ~VotingLocalizer();
  VotingLocalizer(VotingLocalizer&&) noexcept;
  VotingLocalizer& operator=(VotingLocalizer&&) noexcept;

  const LocalizerOptions& options() const { return options_; }
  const std::vector<Segment>& mapSegments() const;
  const std::vector<Corner>& mapCorners() const;  // sorted by amplitude
  const SurfaceGrid& grid() const { return grid_; }
  int threads() const;

  // Where is the partial map (its frame: the robot) in the complete map? Throws InvalidArgument on
  // an empty partial map.
  LocalizationResult localize(const PartialMap& partial) const;
  // The same, returning every re-voted candidate too (best first), for tests and diagnostics.
  LocalizationResult localize(const PartialMap& partial,
                              std::vector<LocalizationCandidate>* candidates) const;

 private:
  struct Map;  // segments, corners and the index over them (the index points into the segments, so
               // they live together behind a pointer that moves with the localizer)
  LocalizerOptions options_;
  std::unique_ptr<const Map> map_;
  SurfaceGrid grid_;
  std::unique_ptr<tbb::task_arena> arena_;
};

}  // namespace selfloc
