#pragma once
// CARMEN logs (plain or gzip, detected by content): FLASER, ODOM and PARAM lines. Other line types and
// comments are skipped. See ../shared/BENCHMARK.md for the FLASER layout:
//   FLASER n r_1 .. r_n x y theta odom_x odom_y odom_theta ipc_ts host logger_ts
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "engine/geometry/pose2.h"
#include "sensors/laser/scan.h"

namespace selfloc::laser {

struct LogScan {
  LaserScan scan;     // ranges in metres, fan per BENCHMARK.md, range limits per ReadOptions
  Pose2 pose;         // the pose on the line (the reference pose in "corrected" logs)
  Pose2 odom;         // the odometry pose on the line
  double stamp = 0.0; // ipc timestamp
  std::size_t line = 0;  // 1-based line number in the file
};

struct OdomReading {
  Pose2 odom;
  double tv = 0.0, rv = 0.0, accel = 0.0;
  double stamp = 0.0;
  std::size_t line = 0;
};

struct CarmenLog {
  std::string path;
  std::vector<LogScan> scans;       // FLASER lines, in file order
  std::vector<OdomReading> odom;    // ODOM lines, in file order
  double frontlaser_offset = 0.0;   // PARAM robot_frontlaser_offset (metres, along robot x)
  std::optional<double> max_range;  // PARAM laser_front_laser_max_range / robot_front_laser_max (if any);
                                    // recorded only: the validity rule uses largest_range (BENCHMARK.md)
  double largest_range = 0.0;       // largest range value over all FLASER lines (before validity rules)
  std::size_t skipped_lines = 0;    // malformed lines skipped when ReadOptions::skip_bad_lines
  std::vector<std::string> skipped_messages;  // "FILE:LINE: message" for each skipped line (first 100)
};

struct ReadOptions {
  // Throw ParseError at the first malformed line (false) or skip such lines and count them (true).
  bool skip_bad_lines = false;
  // Valid ranges: range_min < r < min(range_max, max_range_fraction * largest range in the log).
  // The fraction drops max-range sentinels such as 50 or 81.91 (BENCHMARK.md).
  double range_min = 0.05;
  double range_max = 40.0;
  double max_range_fraction = 0.99;
  // Input bounds, far above real logs (a SICK scan line is about 3 kB, 181 to 1081 rays): a longer
  // line (or a stream with no newline) is a ParseError as soon as the bound is passed, a FLASER line
  // with more rays a ParseError for that line (skipped with skip_bad_lines).
  std::size_t max_line_bytes = std::size_t{1} << 20;
  std::size_t max_rays = 10000;
};

// Reads a CARMEN log. Malformed input raises ParseError naming file and line: a truncated line, a ray
// count that does not match n, a NaN, infinite or negative range, a non-numeric field, an empty file,
// binary garbage (non-text bytes). With skip_bad_lines such lines are skipped and counted instead;
// an empty file or one with no FLASER line is an error in both modes. A file that cannot be opened
// raises IoError. A corrupt or truncated gzip stream raises ParseError.
// Details: FLASER needs its n ranges, 6 pose values and ipc_ts as numbers; the host and logger_ts after
// them may be missing. ODOM needs x y theta tv rv accel ipc_ts. The last PARAM robot_frontlaser_offset
// in the file applies to every scan (LaserScan::laser_offset = (d, 0, 0)). Lines are numbered from 1;
// whole-file errors (empty file, no FLASER line) have line 0. Throws InvalidArgument for bad options.
CarmenLog readCarmenLog(const std::string& path, const ReadOptions& options = {});

// Writes a CARMEN log: PARAM robot_frontlaser_offset, then for each scan its ODOM line (from `odom`)
// and FLASER line, with ranges printed to millimetres. Written to PATH.tmp then renamed. A path ending
// in .gz is written gzip-compressed.
// Details: ODOM (from CarmenLog::odom) and FLASER lines are merged by stamp, ODOM first on equal stamps;
// when CarmenLog::odom is empty each FLASER line gets an ODOM line from its LogScan::odom instead.
// PARAM robot_front_laser_max is written when max_range is set. The fan (angle_min, angle_increment) is
// not written: CARMEN implies it from n. Poses and stamps have 6 decimals. Throws InvalidArgument before
// writing anything for what the reader would reject (non-finite values, negative ranges, fewer than 2
// rays), IoError when the file cannot be written (the temporary file is removed).
void writeCarmenLog(const std::string& path, const CarmenLog& log);

}  // namespace selfloc::laser
