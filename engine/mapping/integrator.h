#pragma once
// Batch integration of a sequence of partial maps (paper section 4, Figure 12): each new partial map
// is integrated onto what came before, without the log's reference poses, then loops are closed.
//  - The corners of the scan's segments are matched onto a local map of the previous scans' segments
//    (in the frame of the previous scan), with the odometry increment as the prior where the log has
//    it: that finds the basin, a few centimetres off.
//  - The pose is refined point-to-line on the raw returns of the previous scans (a submap,
//    engine/points/point_map.h), from the segment pose and from the prior, the one more returns agree with
//    winning: that brings it to about a centimetre. When neither basin holds the scan, wider starts
//    are tried before the prior is kept and the scan counted as a fallback.
//  - A step without odometry is placed by hypotheses instead (search_without_odometry below): the
//    corner matcher's answers and a window search on the submap's returns, each refined, the one the
//    returns agree with most and contradict least winning.
//  - Loop closure and a pose graph with the refinements' covariances (engine/mapping/loop_closure.h).
#include <cstddef>
#include <functional>
#include <utility>
#include <vector>

#include "engine/matching/matcher.h"
#include "engine/points/point_map.h"
#include "engine/mapping/loop_closure.h"
#include "engine/mapping/odometry_increments.h"

namespace selfloc {

// The window search of a step without odometry: turns up to 120 degrees either way.
inline PoseSearchOptions integrationSearch() {
  PoseSearchOptions o;
  o.window_rotation = 2.0943951024;  // 120 degrees
  return o;
}

struct IntegrateOptions {
  bool use_odometry = true;           // ODOM increments as the prior (sensors/laser/odometry.h)
  std::size_t local_map_scans = 5;    // previous scans whose segments form the local map
  // A segment match whose measure is below this fraction of the new scan's segment length is not
  // trusted as the pose: it is refined only after the prior (weak_match_margin), and without a
  // refinement that holds the scan is a fallback.
  double min_measure_fraction = 0.3;
  double prior_max_translation = 0.5;  // metres: odometry gate
  double prior_max_rotation_deg = 15;  // degrees
  int threads = 0;  // 0: all cores
  // Loop closure (engine/mapping/loop_closure.h) over the sequential result, then a pose graph.
  bool loop_closure = true;
  LoopClosureOptions loops;
  // Scan-to-submap: the pose from the segments (or the prior, when they fail) is refined on the raw
  // returns of the last `submap_scans` scans (engine/points/point_map.h). The refined pose is kept when at
  // least `submap_min_inliers` of the scan's returns agree with the submap and it lies within
  // `submap_max_shift` (metres, and that number / 10 in radians) of where it started.
  bool submap = true;
  std::size_t submap_scans = 20;
  double submap_min_inliers = 0.5;
  double submap_max_shift = 0.3;
  // The refinement from the prior replaces the one from the segment pose only if more than this
  // fraction of the returns more agree with it: odometry is a measurement, a guess from the last
  // motion (no odometry) is not, and along a featureless corridor both starts hold as many returns.
  double submap_odometry_margin = 0.0;
  double submap_guess_margin = 0.05;
  // A segment match below min_measure_fraction is refined too, after the others, and replaces their
  // best only if more than this fraction of the returns more agree with it (integrateLog): a weak
  // match is less of a measurement than odometry, so a return or two must not decide for it.
  double weak_match_margin = 0.03;
  // Recovery when neither the segments nor the prior's basin hold the scan: the corner matcher gated
  // to recovery_gate_* around the prior, and the prior turned by multiples of
  // recovery_rotation_step_deg up to recovery_max_rotation_deg either way, each refined on the
  // submap; the one most returns agree with wins if at least recovery_min_inliers of them do.
  bool recovery = true;
  double recovery_gate_translation = 1.0;  // metres
  double recovery_gate_rotation_deg = 45;
  double recovery_rotation_step_deg = 10;
  double recovery_max_rotation_deg = 40;
  double recovery_min_inliers = 0.6;
  // Last, before a step with odometry falls back to it: the refinement from the odometry with the
  // odometry as its prior (odometry_sigma_*), kept when at least anchored_min_inliers of the returns
  // agree and it moved the odometry by less than anchored_max_shift / anchored_max_rotation_deg
  // (0: never). Where walls are far and the scan sees mostly clutter and pillars (an open hall) few
  // returns agree with the submap, but those few still fix what they see and the prior the rest.
  // Such a step is counted in IntegrationResult::anchored, not as a fallback. Off by default: on
  // acapulco (the open hall) 0.25 takes the fallbacks from 180 to 24 and ATE from 0.78 to 0.35 m,
  // but on csail it costs a centimetre of ATE (0.096 -> 0.106 m) and at 0.1 on orebro one anchored
  // step on wrong odometry corrupts the submap of the searched steps after it (0.11 -> 1.2 m);
  // a 0.1 m / 3 degree bound keeps csail (0.086-0.097 m) but loses the hall (1.1-1.3 m).
  // docs/integration.md gives the hall configuration.
  double anchored_min_inliers = 0.0;
  double anchored_max_shift = 0.3;  // metres
  double anchored_max_rotation_deg = 15;
  bool anchored_weak = false;  // weigh an anchored step in the pose graph like a fallback
  // The step check: before a step with odometry falls back to it, the refinement from the odometry
  // with the odometry as its prior (odometry_sigma_*) is kept when it is consistent with the
  // odometry and not worse than it by the scan's own evidence: the correction it makes is within
  // check_max_chi2 of the odometry's Gaussian (3 degrees of freedom: 11.34 is the 99% bound), at
  // least check_min_inliers of the returns agree with the submap, at most check_max_conflict lie in
  // space the last search_conflict_scans scans saw empty, and its score (agreeing less
  // search_conflict_weight times contradicting returns) is at least the odometry's own. A fallback is
  // then a step where the returns speak against every placement but the odometry, not one where too
  // few of them agree for the fractions above (an open hall: walls far, pillars and clutter, most
  // far returns too sparse to agree with anything). The prior keeps the odometry along the
  // directions the returns leave open, and the pose graph gets the step's posterior covariance (the
  // returns' information plus the odometry's). Such a step counts in IntegrationResult::anchored.
  // Off by default: it takes acapulco's fallbacks from 180 to 79 and places those steps closer to
  // the reference than the odometry (median 6.4 against 7.4 cm), but the ATE there is decided by the
  // loops (0.781 -> 0.765 m), csail's goes from 0.096 to 0.101 m, and on orebro, whose few odometry
  // steps sit between searched ones, four checked steps (each within 6 cm of the reference) change
  // the searched steps after them and its ATE goes from 0.108 to 1.22 m (docs/integration.md).
  bool step_check = false;
  bool check_weak = false;  // weigh such a step in the pose graph like a fallback
  double check_min_inliers = 0.1;
  double check_max_chi2 = 11.34;
  double check_max_conflict = 0.05;
  // The odometry increment as a Gaussian prior of the refinement (0: none): it fixes what the
  // returns leave open, the position along a featureless corridor.
  double odometry_sigma_translation = 0.1;  // metres
  double odometry_sigma_rotation_deg = 5;
  // Without odometry for a step (--no-odometry, or a log whose ODOM lines cover few of its steps) the
  // last motion is a poor guess: a robot may drive metres and then turn on the spot, where the corner
  // matcher alone, from the guess or from no prior, is often wrong. Such a step is placed by
  // hypotheses instead: the corner match gated around the guess, the guess itself, the prior-free
  // corner match and the best poses of a window search on the submap (engine/points/point_map.h),
  // each refined on the submap's returns. The winner has the largest score
  //   (fraction of returns that agree) - search_conflict_weight * (fraction that contradict what the
  //   last `search_conflict_scans` scans saw: the new scan's returns in their free space and theirs
  //   in its) - search_motion_weight_rotation * |turn| - search_motion_weight_translation * |shift
  //   from the guess|,
  // among those with at least `search_min_inliers` agreeing returns and turned at most the search
  // window (in a corridor a larger turn is most often its mirror image); a pose other than the gated
  // corner match must beat it by `search_guess_margin`, and when that match holds at least
  // `search_trigger_inliers` of the returns it is kept without a search. The motion terms only break
  // near ties (a corridor matched a door further, a room turned by 90 degrees). Results on a log
  // with few odometry steps are sensitive to these settings (docs/tuning-notes.md).
  bool search_without_odometry = true;
  PoseSearchOptions search = integrationSearch();
  double search_conflict_weight = 2.0;
  std::size_t search_conflict_scans = 5;
  double search_free_margin = 0.2;  // metres: how deep in free space a return must lie to contradict
  double search_min_inliers = 0.2;
  double search_motion_weight_rotation = 0.2;      // per radian
  double search_motion_weight_translation = 0.03;  // per metre
  double search_guess_margin = 0.05;
  double search_trigger_inliers = 0.9;
  // The last motion as a weak Gaussian prior of every hypothesis' refinement (0: none): it decides
  // only what the returns leave open (the position along a featureless corridor, where a start of
  // the window search would otherwise stay wherever it began), as odometry does with
  // odometry_sigma_*. Metres and degrees; from the second step on (the first has no last motion).
  double guess_sigma_translation = 0.0;
  double guess_sigma_rotation_deg = 20.0;
  // When the winner holds fewer than submap_min_inliers of the returns, the hypotheses that score
  // within alternative_margin of it (the contenders) are refined again from a grid around each: moved
  // by -1, 0, 1 times search_restart_offset metres along each axis and search_restart_rotation_deg in
  // heading, scored the same way; such a restart must beat the best by search_guess_margin (0: no
  // restarts). With more overlap the basins are wide and the search's poses lie in them. The window
  // search keeps the best pose of each suppression cell (search.nms_translation, nms_rotation), and
  // where the new scan overlaps the submap little the refinement's basins are narrower than a cell, so
  // the true optimum may have been suppressed. Half the suppression radius in each dimension covers
  // a cell.
  double search_restart_offset = 0.2;
  double search_restart_rotation_deg = 2.8647889757;  // 0.05 rad
  // The other placements of such a step that score within `alternative_margin` of the winner and lie
  // at least `alternative_min_distance` metres from it (and from each other) are kept as
  // alternatives: in a periodic corridor the right one is often second by a few returns, and only a
  // loop can tell them apart (LoopClosureOptions::alternative_cost_ratio).
  double alternative_margin = 0.12;
  double alternative_min_distance = 0.5;
  PointMapOptions point_map;
  PointMatchOptions point_match;
  MatcherOptions matcher;             // threads is set from the field above
  void validate() const;
};

struct IntegrationResult {
  std::vector<Pose2> poses;        // one per scan, first scan at the origin
  std::vector<bool> fallback;      // per scan: the prior was kept (scan 0: false)
  std::vector<PartialMap> maps;    // per scan, in its own frame (segments and free space)
  // Per scan k > 0: the Hessian of the point refinement that placed it (PointMatchResult::hessian, in
  // scan k-1's frame); zero when the step was not refined on points.
  std::vector<Eigen::Matrix3d> step_hessian;
  // Per scan k > 0: other placements of scan k in scan k-1's frame (IntegrateOptions::alternative_margin).
  std::vector<std::vector<StepAlternative>> step_alternatives;
  std::size_t alternatives_taken = 0;  // steps loop closure moved to one of their alternatives
  std::size_t fallbacks = 0;
  std::size_t anchored = 0;            // steps placed by the odometry-anchored refinement (step_check, anchored_min_inliers)
  std::vector<bool> anchored_step;     // per scan: placed so (scan 0: false)
  std::vector<bool> checked_step;      // per scan: placed by the step check (scan 0: false)
  std::size_t odometry_intervals = 0;  // intervals with an odometry prior
  std::size_t searched = 0;            // steps placed by hypotheses (search_without_odometry)
  std::size_t loops_tried = 0;         // loop candidates verified
  std::size_t loops_relocalized = 0;   // of which proposed by prior-free relocalization
  std::size_t loops = 0;               // loop edges in the final pose graph
  std::vector<CovarianceEdge> loop_edges;  // those edges
  double seconds = 0.0;            // integration only (parsing excluded)
  // Cost per scan (how it grows with the log, issue 14): per scan, the time its sequential placement
  // took plus the time spent on it as a loop end; and the time of the pose-graph optimizations, which
  // are over the whole graph.
  std::vector<double> scan_seconds;
  std::vector<LoopEndWork> loop_work;  // per scan: its work as a loop end (LoopClosureResult::end_work)
  double graph_seconds = 0.0;
};

// The starts of the local restarts of a step placed by hypotheses (IntegrateOptions::
// search_restart_offset): of the refined placements `scored` (score, scan k in scan k-1's frame), those
// within alternative_margin of `best_score`, each but the ones within half a grid step of an earlier
// one, with the 26 poses around it at -1, 0, 1 steps in x, y and heading. Empty when the offset is 0.
std::vector<Pose2> restartStarts(const std::vector<std::pair<double, Pose2>>& scored, double best_score,
                                 const IntegrateOptions& options);

// Integrates the partial maps of consecutive scans (each in its own robot frame, with its free space and
// returns) into poses; `odometry` holds the measured increments between them (empty: none). The first
// scan is the origin. progress(done, total) is called after each scan, loop_progress(done, total)
// after each loop end of the loop search (LoopProgress).
IntegrationResult integrate(std::vector<PartialMap> maps, const ScanOdometry& odometry,
                            const IntegrateOptions& options,
                            const std::function<void(std::size_t, std::size_t)>& progress = {},
                            const LoopProgress& loop_progress = {});

}  // namespace selfloc
