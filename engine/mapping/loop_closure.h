#pragma once
// Loop closure of a batch integration (an extension of paper section 4): edges between a scan and
// older scans of the same place, found two ways, verified on the raw returns, and optimized with the
// sequential edges in a pose graph (Ceres).
//  - Near the estimate: the older scans within a radius of the current estimate, matched with the
//    estimate as the prior (corners, then points). Cheap, and enough while the drift is small.
//  - Anywhere: the scan and its neighbours are relocalized with no prior in the merged segment map
//    of the older scans (engine/localization/voting_localizer.h); the older scan nearest the answer
//    is the candidate. This finds the loops the drift has carried out of any radius.
// Every candidate is refined point-to-line on the returns of the older scans around it
// (engine/points/point_map.h) and kept only if most returns agree, few fall into space those scans
// saw empty, and the correction is plausible for the distance travelled since; one whose returns are
// only marginally convincing (a place that changed) is kept in a later round where the estimate the
// confident loops closed already predicts it. Loops the optimized graph still disagrees with are
// dropped and the graph is optimized again without them.
#include <cstddef>
#include <functional>
#include <vector>

#include "engine/matching/matcher.h"
#include "engine/points/point_map.h"
#include "engine/mapping/pose_graph.h"
#include "engine/mapping/pose_graph_covariance.h"
#include "engine/localization/voting_localizer.h"

namespace selfloc {

struct LoopClosureOptions {
  // Candidates: every `stride`-th scan is a loop end; older scans at least `min_gap` scans back (and
  // that far apart from each other) within `radius` metres of it on the estimate, the nearest
  // `candidates` of them.
  std::size_t stride = 2;
  std::size_t min_gap = 30;
  std::size_t candidates = 3;
  double radius = 4.0;
  // The estimate as the corner matcher's prior, gated to this (metres, degrees).
  double gate_translation = 1.5;
  double gate_rotation_deg = 30;
  // Relocalization with no prior, in the first round, every `relocalize_stride`-th loop end (0: never)
  // that found no loop near the estimate: scans k - relocalize_half .. k + relocalize_half placed by the estimate, in the merged
  // segments of the scans older than min_gap, rebuilt every `relocalize_rebuild` scans. The answer
  // must land within `relocalize_radius` metres of an older scan.
  std::size_t relocalize_stride = 4;
  std::size_t relocalize_half = 1;
  std::size_t relocalize_rebuild = 50;
  double relocalize_radius = 2.0;
  // Bounded cost: a relocalization searches only the old scans within the gate of the estimate,
  // max_correction + drift_per_metre * (path length since the first scan), at most
  // relocalize_max_gate metres (the drift model's bound on how far the estimate can be from the
  // place; the cap is what keeps the cost per scan flat on a long log), and of those only the most
  // recent relocalize_cell_scans of each relocalize_cell-metre square of scan positions (a place
  // visited eight times is in the map once, not eight times). A localizer is reused while the
  // estimate stays within relocalize_reuse metres of where it was built (its scans are those within
  // gate + reuse) and no rebuild step has passed.
  double relocalize_max_gate = 15.0;
  // Loops correct the search as it goes (off by default): once a loop end has a confident loop, the
  // later ends are looked for where that loop puts the estimate (moved rigidly), the old scans are
  // indexed where they were looked for, and the relocalization gate counts the path since that
  // loop, not since the first scan. A log that revisits its places (every copy of a log made
  // longer) then finds its loops near the corrected estimate instead of relocalizing in a gate-sized
  // map at every end. Off because it costs intel 0.062 -> 0.086 m and orebro 0.108 -> 0.129 m ATE
  // (docs/integration.md): one loop that the graph later drops moves the search of the ends after it.
  bool track_loops = false;
  double relocalize_reuse = 3.0;
  double relocalize_cell = 2.0;
  std::size_t relocalize_cell_scans = 3;
  LocalizerOptions localizer;  // threads: the integration's
  // Verification on the returns of the older scans j - submap_half .. j + submap_half: at least
  // `min_point_inliers` of the new scan's returns agree (PointMatchOptions::inlier_distance), at
  // most `max_free_conflict` of them lie deeper than `free_margin` metres in space those scans saw
  // empty, and the refinement moves the candidate by at most `max_refine_shift` metres (and a tenth
  // of it in radians).
  std::size_t submap_half = 3;
  double min_point_inliers = 0.5;
  double max_free_conflict = 0.08;
  double free_margin = 0.2;
  double max_refine_shift = 0.3;
  // Marginal loops: a candidate that fails those bounds but has at least marginal_min_point_inliers
  // agreeing and at most marginal_max_free_conflict contradicting returns is kept only in a later
  // round (once the confident loops have closed the estimate) and only where the estimate already
  // predicts it within consistency_translation and consistency_rotation_deg, the bounds within
  // which the graph keeps a loop. A right loop can look marginal when the place changed (a door
  // opened, people passed); a wrong one must then both look nearly right and agree with the graph.
  // Such a loop corrects the graph locally but cannot pull it into another basin. Fractions of the
  // new scan's returns; equal to the bounds above: no marginal loops.
  double marginal_min_point_inliers = 0.40;
  double marginal_max_free_conflict = 0.20;
  // The correction a loop applies to the estimate must be below max_correction + drift_per_metre *
  // (path length between the two scans), metres.
  double max_correction = 0.3;
  double drift_per_metre = 0.05;
  // Detection on the optimized estimate and optimization alternate this many times.
  int rounds = 2;
  // Edge covariances from the point refinement's Hessian (engine/mapping/pose_graph_covariance.h), each
  // return's distance to its line counted with `point_sigma` metres, each direction's standard
  // deviation between the min and max below (metres, radians). Off, or for an edge without a
  // refinement, the fixed sigmas after them.
  bool covariance_from_points = true;
  double point_sigma = 0.1;
  double min_sigma_translation = 0.01, min_sigma_rotation = 0.002;
  double max_sigma_translation = 0.3, max_sigma_rotation = 0.05;
  // Edge weights (standard deviations): sequential matches, sequential fallbacks (a guess), loops.
  double sequential_sigma_translation = 0.05, sequential_sigma_rotation = 0.01;
  double fallback_sigma_translation = 0.3, fallback_sigma_rotation = 0.1;
  double loop_sigma_translation = 0.1, loop_sigma_rotation = 0.03;
  // After optimizing, a loop edge the graph disagrees with by more than this is dropped.
  double consistency_translation = 0.3;  // metres
  double consistency_rotation_deg = 3.0;
  // A step with alternative placements (LoopClosureInput::alternatives) is moved to the one under
  // which the optimized graph's cost falls below `alternative_cost_ratio` of its cost with the step as
  // placed: a sequential edge aliased by a corridor section is confident, so the loops cannot stretch
  // it and instead bend the path around it (0: never). One at a time, the best first; of the
  // alternatives whose costs are within `alternative_cost_tie` (relative) of the best, the earliest
  // step's, since the graph often cannot tell which step of a run was aliased.
  double alternative_cost_ratio = 0.7;
  double alternative_cost_tie = 0.05;
  void validate() const;  // throws InvalidArgument
};

// Another placement of a sequential step: scan k in scan k-1's frame, and how much less its
// hypothesis scored than the one taken (IntegrateOptions::alternative_margin).
struct StepAlternative {
  Pose2 T;
  double deficit = 0.0;
};

struct LoopClosureInput {
  const std::vector<PartialMap>& maps;     // per scan, own frame
  const std::vector<ScanPoints>& points;   // per scan, own frame
  const std::vector<bool>& fallback;       // per scan: the sequential step is a guess (kept or leaned on its prior)
  const std::vector<Eigen::Matrix3d>& step_hessian;  // per scan: IntegrationResult::step_hessian
  // Per scan k > 0, or none: other placements of scan k in scan k-1's frame
  // (IntegrationResult::step_alternatives).
  const std::vector<std::vector<StepAlternative>>* alternatives = nullptr;
};

// The work one loop end cost (all rounds), counted rather than timed so that a test can bound it:
// what the loop search does per scan must not grow with the log (issue 14).
struct LoopEndWork {
  std::size_t matches = 0;          // corner matches of a candidate's segments (near the estimate)
  std::size_t verifications = 0;    // point refinements of a candidate (LoopFinder::verify)
  std::size_t point_maps = 0;       // submaps of older returns built for them (not from the cache)
  std::size_t localizations = 0;    // prior-free relocalizations in the old segment map
  std::size_t localizer_builds = 0; // old segment maps built for them
  std::size_t localizer_scans = 0;  // older scans in the maps built (sum over the builds)
  double near_seconds = 0.0, build_seconds = 0.0, localize_seconds = 0.0;
};

// Progress of the loop search: (loop ends done, loop ends in all rounds so far and the next).
using LoopProgress = std::function<void(std::size_t, std::size_t)>;

struct LoopClosureResult {
  std::vector<Pose2> poses;          // optimized (the input poses when no loop survived)
  std::vector<CovarianceEdge> loop_edges;  // the loop edges of the final graph
  std::size_t tried = 0;             // candidates verified
  std::size_t relocalized = 0;       // of which proposed by relocalization
  std::size_t alternatives_taken = 0;  // steps moved to an alternative placement
  // Cost: per scan, the time spent on it as a loop end (all rounds); the pose-graph optimizations
  // (and alternative trials), which are over the whole graph.
  std::vector<double> end_seconds;
  std::vector<LoopEndWork> end_work;  // per scan (zero for a scan that is no loop end)
  double graph_seconds = 0.0;
};

// Closes loops over `poses` (world frame, one per scan). `matcher` integrates the candidates' segment
// maps; `threads` is given to the localizer and the pose graph.
LoopClosureResult closeLoops(const LoopClosureInput& input, std::vector<Pose2> poses, const Matcher& matcher,
                             const LoopClosureOptions& options, const PointMapOptions& point_map,
                             const PointMatchOptions& point_match, int threads,
                             const LoopProgress& progress = {});

// How a verified loop candidate's returns judge it: at least min_point_inliers agree and at most
// max_free_conflict contradict (confident), or within the marginal bounds (marginal), or neither.
enum class LoopEvidence { rejected, marginal, confident };
LoopEvidence judgeLoopEvidence(double inlier_fraction, double conflict_fraction, const LoopClosureOptions& options);

// Whether a loop with that evidence joins the graph: a confident one always; a marginal one only when
// the estimate was closed by an earlier round's loops (`estimate_closed`) and `disagreement` (the
// loop's pose against the estimate's) lies within consistency_translation and
// consistency_rotation_deg (LoopClosureOptions::marginal_min_point_inliers).
bool admitLoop(LoopEvidence evidence, bool estimate_closed, const PoseError& disagreement,
               const LoopClosureOptions& options);

// Moves sequential steps to their alternative placements (`alternatives[k]`: scan k in scan k-1's
// frame; edge k-1 of `sequential` is step k) where that lets the graph agree with `loops` much better
// (LoopClosureOptions::alternative_cost_ratio), the best first, until none does. Updates `sequential`
// and, when a step moved, `poses` to the optimized graph; returns how many steps moved.
std::size_t takeAlternatives(const std::vector<std::vector<StepAlternative>>& alternatives,
                             const LoopClosureOptions& options, std::vector<CovarianceEdge>& sequential,
                             const std::vector<CovarianceEdge>& loops, std::vector<Pose2>& poses, int threads);

}  // namespace selfloc
