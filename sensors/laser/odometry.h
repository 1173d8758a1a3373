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

#include "engine/mapping/odometry_increments.h"
#include "sensors/laser/carmen_log.h"

namespace selfloc {


ScanOdometry scanOdometry(const laser::CarmenLog& log);

}  // namespace selfloc
