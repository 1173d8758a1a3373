#include "sensors/laser/odometry.h"

#include <algorithm>

namespace selfloc {

namespace {
bool samePose(const Pose2& a, const Pose2& b) {
  return std::abs(a.x - b.x) < 1e-6 && std::abs(a.y - b.y) < 1e-6 && std::abs(wrapAngle(a.theta - b.theta)) < 1e-6;
}
}  // namespace

ScanOdometry scanOdometry(const laser::CarmenLog& log) {
  ScanOdometry out;
  const std::size_t n = log.scans.size();
  if (n < 2) return out;
  out.increments.assign(n - 1, Pose2());
  out.measured.assign(n - 1, false);
  // Walk ODOM readings and scans in file order: the increment between two consecutive readings
  // belongs to the scan interval the second reading falls in.
  std::size_t s = 0;  // scans with line < current reading's line: the reading lies after scan s-1
  const auto& odom = log.odom;
  for (std::size_t r = 0; r < odom.size(); ++r) {
    while (s < n && log.scans[s].line < odom[r].line) ++s;
    if (r == 0 || s == 0 || s >= n) continue;  // before the first scan or after the last
    const std::size_t interval = s - 1;          // between scan s-1 and scan s
    const auto& prev = odom[r - 1];
    const auto& scan = log.scans[s - 1];
    // A reset: the first reading after a scan, equal to that scan's reference pose.
    if (prev.line < scan.line && samePose(odom[r].odom, scan.pose)) {
      ++out.resets;
      continue;
    }
    // Readings on both sides of a scan still give motion: the part before the scan belongs to the
    // previous interval, but splitting it is not possible without interpolation, so it is credited
    // to the interval of the later reading.
    out.increments[interval] = out.increments[interval] * relativePose(prev.odom, odom[r].odom);
    out.measured[interval] = true;
  }
  return out;
}

}  // namespace selfloc
