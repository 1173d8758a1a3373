#pragma once
// What `selfloc integrate` writes into its output folder: trajectory.tum (TUM), map.yaml + map.pgm
// (ROS map_server), map.png (the grid with the trajectory), segments.txt (the global segment map:
// every scan's segments at its estimated pose, merged where they overlap, engine/mapping/segment_map.h, in the
// format of robot/io/segment_map_io.h), segments.svg (those merged segments and the trajectory, with the
// raw and merged counts) and report.json. Each file is written to a temporary name and renamed.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "engine/mapping/segment_map.h"
#include "engine/grid/vote_grid.h"
#include "robot/protocols/integrate_log.h"
#include "robot/io/trajectory.h"

namespace selfloc {

// The vote grid of section 2.3 built from every scan's free space at the given world poses.
VoteGrid buildVoteGrid(const std::vector<PartialMap>& maps, const std::vector<Pose2>& poses,
                       const VoteGridOptions& options = {});

// Every scan's segments placed at its world pose, scan after scan: the input of the segment map.
std::vector<Segment> worldSegments(const std::vector<PartialMap>& maps, const std::vector<Pose2>& poses);

struct IntegrationReport {
  std::string dataset;
  std::size_t scans = 0;
  double seconds = 0.0;
  std::size_t fallbacks = 0;
  bool odometry = false;
  // Steps (scan intervals) with an odometry prior, and steps placed by the window-search hypotheses
  // because they had none (IntegrateOptions::search_without_odometry): a log whose ODOM lines cover
  // few of its steps is integrated mostly without odometry, and says so.
  std::size_t odometry_intervals = 0;
  std::size_t searched_steps = 0;
  std::size_t alternatives_taken = 0;  // searched steps loop closure moved to another placement
  std::size_t anchored_steps = 0;      // placed by the odometry-anchored refinement (IntegrateOptions::anchored_min_inliers)
  bool loop_closure = false;
  std::size_t loops = 0;
  std::optional<AlignedErrors> errors;  // when the log has reference poses (P3)
  // Free-cell IoU of the grid at the (ATE-aligned) estimated poses against the grid at the
  // reference poses, when the log has them.
  std::optional<double> map_free_iou;
  // The segment map: raw segments in, merged segments out (report.json's map_raw_segments and
  // map_segments) and the time the merge took. Filled by writeIntegrationOutputs, which builds the map,
  // not by reportOf.
  std::optional<std::size_t> map_raw_segments;
  std::optional<std::size_t> map_segments;
  std::optional<double> map_merge_seconds;
  // Cost per scan (IntegrationResult::scan_seconds): the mean over the first and the last
  // min(1000, scans) scans, milliseconds; and the pose-graph optimizations' seconds. On a log made
  // longer (scripts/long_log.py) the two means show how the cost per scan grows with the log.
  double scan_ms_first = 0.0, scan_ms_last = 0.0;
  double graph_seconds = 0.0;
};

IntegrationReport reportOf(const laser::CarmenLog& log, const IntegrationResult& result,
                           bool odometry, bool has_reference);
std::string reportJson(const IntegrationReport& report);

// The names of integrate's output set (config.yaml comes in through extra_files).
inline constexpr std::array<const char*, 8> kIntegrationFiles{
    "trajectory.tum", "map.yaml", "map.pgm", "map.png", "segments.txt", "segments.svg", "report.json", "config.yaml"};

// Writes every output into `dir` (created if missing); returns the path of map.png. report.json is
// `report` with the segment map's fields filled in. When the merged map is empty (no scan has a
// segment, or `merge.min_support` dropped them all) segments.txt is not written (none of an earlier
// run remains). Throws InvalidArgument for bad `merge` options before writing anything.
// The whole set is written into a temporary folder beside `dir` and swapped in (OutputFolder,
// robot/io/atomic_file.h): a kill at any point leaves `dir` wholly old or wholly new, and `dir` must be
// new or hold only these names. `extra_files` (name, content) join the set (e.g. config.yaml).
std::string writeIntegrationOutputs(const laser::CarmenLog& log, const IntegrationResult& result,
                                    const IntegrationReport& report, const std::string& dir,
                                    const SegmentMergeOptions& merge = {}, const VoteGridOptions& grid = {},
                                    const std::vector<std::pair<std::string, std::string>>& extra_files = {});

}  // namespace selfloc
