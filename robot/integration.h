#pragma once
// Batch integration of a laser log (issue 3, paper section 4 / Figure 12): each new partial map is
// integrated onto what came before (a local map of the previous scans' segments, in the frame of the
// previous scan), without the log's reference poses. Odometry, where the log has it, is the prior;
// where a match is poor the prior is kept instead and the scan is counted as a fallback.
#include <cstddef>
#include <functional>
#include <vector>

#include "engine/matcher.h"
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
  double seconds = 0.0;            // integration only (parsing excluded)
};

IntegrationResult integrateLog(const laser::CarmenLog& log, const IntegrateOptions& options,
                               const std::function<void(std::size_t, std::size_t)>& progress = {});

}  // namespace selfloc
