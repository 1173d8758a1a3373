#pragma once
// Batch integration of a laser log (issue 3, paper section 4 / Figure 12): each new partial map is
// integrated onto what came before, without the log's reference poses, then loops are closed.
//  - The corners of the scan's segments are matched onto a local map of the previous scans' segments
//    (in the frame of the previous scan), with the odometry increment as the prior where the log has
//    it: that finds the basin, a few centimetres off.
//  - The pose is refined point-to-line on the raw returns of the previous scans (a submap,
//    engine/point_map.h), from the segment pose and from the prior, the one more returns agree with
//    winning: that brings it to about a centimetre. When neither basin holds the scan, wider starts
//    are tried before the prior is kept and the scan counted as a fallback.
//  - Loop closure and a pose graph with the refinements' covariances (robot/loop_closure.h).
#include <cstddef>
#include <functional>
#include <vector>

#include "engine/matcher.h"
#include "engine/point_map.h"
#include "robot/loop_closure.h"
#include "sensors/laser/carmen_log.h"
#include "sensors/laser/segment_extraction.h"

namespace selfloc {

struct IntegrateOptions {
  bool use_odometry = true;           // ODOM increments as the prior (robot/odometry.h)
  std::size_t local_map_scans = 5;    // previous scans whose segments form the local map
  // A segment match whose measure is below this fraction of the new scan's segment length is not a
  // start of the point refinement (and, without one, the scan is a fallback).
  double min_measure_fraction = 0.3;
  double prior_max_translation = 0.5;  // metres: odometry gate
  double prior_max_rotation_deg = 15;  // degrees
  int threads = 1;
  // Loop closure (robot/loop_closure.h) over the sequential result, then a pose graph.
  bool loop_closure = true;
  LoopClosureOptions loops;
  // Scan-to-submap: the pose from the segments (or the prior, when they fail) is refined on the raw
  // returns of the last `submap_scans` scans (engine/point_map.h). The refined pose is kept when at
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
  // The odometry increment as a Gaussian prior of the refinement (0: none): it fixes what the
  // returns leave open, the position along a featureless corridor.
  double odometry_sigma_translation = 0.1;  // metres
  double odometry_sigma_rotation_deg = 5;
  PointMapOptions point_map;
  PointMatchOptions point_match;
  laser::SegmentExtractionOptions extraction;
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
  std::size_t fallbacks = 0;
  std::size_t odometry_intervals = 0;  // intervals with an odometry prior
  std::size_t loops_tried = 0;         // loop candidates verified
  std::size_t loops_relocalized = 0;   // of which proposed by prior-free relocalization
  std::size_t loops = 0;               // loop edges in the final pose graph
  std::vector<CovarianceEdge> loop_edges;  // those edges
  double seconds = 0.0;            // integration only (parsing excluded)
};

IntegrationResult integrateLog(const laser::CarmenLog& log, const IntegrateOptions& options,
                               const std::function<void(std::size_t, std::size_t)>& progress = {});

}  // namespace selfloc
