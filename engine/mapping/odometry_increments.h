#pragma once
// The motion between consecutive scans as odometry measured it: the prior of batch integration. Which
// sensor or log it came from is the adapter's business (sensors/laser/odometry.h for CARMEN logs).
#include <vector>

#include "engine/geometry/pose2.h"

namespace selfloc {

struct ScanOdometry {
  // increments[k]: motion from scan k to scan k+1 in scan k's robot frame (size scans - 1).
  std::vector<Pose2> increments;
  std::vector<bool> measured;  // false where no ODOM reading lies between the two scans
  std::size_t resets = 0;      // reset jumps skipped (corrected logs)
  bool any() const;
};

}  // namespace selfloc
