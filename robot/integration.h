#pragma once
// Batch integration of a laser log (issue 3, paper section 4 / Figure 12): each new partial map is
// integrated onto what came before (a local map of the previous scans' segments, in the frame of the
// previous scan), without the log's reference poses. Odometry, where the log has it, is the prior;
// where a match is poor the prior is kept instead and the scan is counted as a fallback.
#include <cstddef>
#include <functional>
#include <vector>

#include "engine/matcher.h"
#include "engine/pose_graph.h"
#include "sensors/laser/carmen_log.h"
#include "sensors/laser/segment_extraction.h"

namespace selfloc {

struct IntegrateOptions {
  bool use_odometry = true;           // ODOM increments as the prior (robot/odometry.h)
  std::size_t local_map_scans = 5;    // previous scans whose segments form the local map
  // A match whose measure is below this fraction of the new scan's segment length is a fallback.
  double min_measure_fraction = 0.3;
  double prior_max_translation = 0.5;  // metres: odometry gate
  double prior_max_rotation_deg = 15;  // degrees
  int threads = 1;
  // Loop closure: every `loop_stride`-th scan is matched onto the scans near it (within
  // `loop_radius` on the current estimate) that are at least `loop_min_gap` scans older, with the
  // estimate as a prior gated to `loop_gate_translation` / `loop_gate_rotation_deg`; a match above
  // `loop_min_fraction` whose correction is plausible for the distance travelled since (at most
  // loop_max_correction + loop_drift_per_metre * path length) becomes a robust edge of a pose graph
  // (Ceres) over the sequential matches. Detection and optimization alternate `loop_rounds` times.
  bool loop_closure = true;
  std::size_t loop_stride = 2;
  std::size_t loop_min_gap = 30;
  std::size_t loop_candidates = 3;
  double loop_radius = 4.0;
  double loop_gate_translation = 1.5;
  double loop_gate_rotation_deg = 30;
  double loop_min_fraction = 0.6;
  double loop_min_point_inliers = 0.3;  // fraction of the new scan's points within 5 cm of the old's
  double loop_max_correction = 0.3;
  double loop_drift_per_metre = 0.05;
  int loop_rounds = 2;
  // After optimizing, a loop edge the graph disagrees with by more than this is dropped.
  double loop_consistency_translation = 0.3;  // metres
  double loop_consistency_rotation_deg = 3.0;
  laser::SegmentExtractionOptions extraction;
  MatcherOptions matcher;             // threads is set from the field above
  void validate() const;
};

struct IntegrationResult {
  std::vector<Pose2> poses;        // one per scan, first scan at the origin
  std::vector<bool> fallback;      // per scan: the prior was kept (scan 0: false)
  std::vector<PartialMap> maps;    // per scan, in its own frame (segments and free space)
  std::size_t fallbacks = 0;
  std::size_t odometry_intervals = 0;  // intervals with an odometry prior
  std::size_t loops_tried = 0;         // loop-closure matches attempted
  std::size_t loops = 0;               // loop edges in the final pose graph
  std::vector<PoseEdge> loop_edges;    // those edges
  double seconds = 0.0;            // integration only (parsing excluded)
};

IntegrationResult integrateLog(const laser::CarmenLog& log, const IntegrateOptions& options,
                               const std::function<void(std::size_t, std::size_t)>& progress = {});

}  // namespace selfloc
