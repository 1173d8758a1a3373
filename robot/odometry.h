#pragma once
// Odometry between consecutive scans of a CARMEN log, from its ODOM lines: the prior that batch
// integration may use (BENCHMARK.md P3: "odometry from ODOM lines may be used as a prior").
//
// Two kinds of ODOM stream occur. Raw logs (and selfloc's simulator) carry one continuous odometry
// frame. The "corrected" Radish logs reset the stream to the scan's reference pose on the ODOM line
// right after each FLASER line, then integrate odometry from there. The FLASER line's own odometry
// fields equal its reference pose in those logs, so they must never be used: only increments between
// consecutive ODOM readings are, skipping the jump of a reset.
#include <vector>

#include "sensors/laser/carmen_log.h"

namespace selfloc {

struct ScanOdometry {
  // increments[k]: motion from scan k to scan k+1 in scan k's robot frame (size scans - 1).
  std::vector<Pose2> increments;
  std::vector<bool> measured;  // false where no ODOM reading lies between the two scans
  std::size_t resets = 0;      // reset jumps skipped (corrected logs)
  bool any() const;
};

ScanOdometry scanOdometry(const laser::CarmenLog& log);

}  // namespace selfloc
