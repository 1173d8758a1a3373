#include "robot/protocols/integration_outputs.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "engine/error.h"
#include "robot/io/atomic_file.h"
#include "robot/io/report_json.h"
#include "robot/io/map_io.h"
#include "robot/io/segment_map_io.h"
#include "robot/io/svg.h"

namespace selfloc {

VoteGrid buildVoteGrid(const std::vector<PartialMap>& maps, const std::vector<Pose2>& poses,
                       const VoteGridOptions& options) {
  VoteGrid grid(options);
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const FreeSpace& f = maps[k].free_space;
    grid.addScan(poses[k] * f.sensor, f.angle_min, f.angle_increment, f.range);
  }
  return grid;
}

std::vector<Segment> worldSegments(const std::vector<PartialMap>& maps, const std::vector<Pose2>& poses) {
  std::vector<Segment> world;
  for (std::size_t k = 0; k < poses.size(); ++k)
    for (const Segment& s : maps[k].segments) world.push_back(s.transformed(poses[k]));
  return world;
}

IntegrationReport reportOf(const laser::CarmenLog& log, const IntegrationResult& result, bool odometry,
                           bool has_reference) {
  IntegrationReport r;
  r.dataset = std::filesystem::path(log.path).filename().string();
  r.scans = result.poses.size();
  r.seconds = result.seconds;
  r.fallbacks = result.fallbacks;
  r.loops = result.loops;
  r.odometry = odometry;
  r.odometry_intervals = result.odometry_intervals;
  r.searched_steps = result.searched;
  r.alternatives_taken = result.alternatives_taken;
  r.graph_seconds = result.graph_seconds;
  r.anchored_steps = result.anchored;
  if (const std::size_t n = result.scan_seconds.size(); n > 0) {
    const std::size_t m = std::min<std::size_t>(1000, n);
    double first = 0, last = 0;
    for (std::size_t k = 0; k < m; ++k) first += result.scan_seconds[k], last += result.scan_seconds[n - 1 - k];
    r.scan_ms_first = 1e3 * first / static_cast<double>(m);
    r.scan_ms_last = 1e3 * last / static_cast<double>(m);
  }
  if (has_reference && r.scans >= 2) {
    const std::vector<double> stamps = scanStamps(log);
    Trajectory est;
    for (std::size_t k = 0; k < r.scans; ++k) est.push_back({stamps[k], result.poses[k]});
    r.errors = evaluateTrajectory(est, referenceTrajectory(log));
    std::vector<Pose2> aligned, reference;
    for (std::size_t k = 0; k < r.scans; ++k) {
      aligned.push_back(r.errors->alignment * result.poses[k]);
      reference.push_back(log.scans[k].pose);
    }
    r.map_free_iou = freeCellIoU(buildVoteGrid(result.maps, aligned), buildVoteGrid(result.maps, reference));
  }
  return r;
}

std::string reportJson(const IntegrationReport& r) {
  Json j;
  j["protocol"] = "P3 integrate";
  j["dataset"] = r.dataset;
  j["scans"] = r.scans;
  j["seconds"] = reportNumber(r.seconds);
  j["scans_per_s"] = reportNumber(r.seconds > 0 ? static_cast<double>(r.scans) / r.seconds : 0.0);
  j["fallbacks"] = r.fallbacks;
  j["odometry"] = r.odometry;
  j["odometry_intervals"] = r.odometry_intervals;
  j["intervals"] = r.scans > 0 ? r.scans - 1 : 0;
  j["searched_steps"] = r.searched_steps;
  j["alternatives_taken"] = r.alternatives_taken;
  j["anchored_steps"] = r.anchored_steps;
  j["loop_closure"] = r.loop_closure;
  j["loop_edges"] = r.loops;
  j["scan_ms_first_1000"] = reportNumber(r.scan_ms_first);
  j["scan_ms_last_1000"] = reportNumber(r.scan_ms_last);
  j["graph_seconds"] = reportNumber(r.graph_seconds);
  if (r.errors) writeErrorFields(j, *r.errors);
  if (r.map_free_iou) j["map_free_iou"] = reportNumber(*r.map_free_iou);
  if (r.map_raw_segments) j["map_raw_segments"] = *r.map_raw_segments;
  if (r.map_segments) j["map_segments"] = *r.map_segments;
  if (r.map_merge_seconds) j["map_merge_seconds"] = reportNumber(*r.map_merge_seconds);
  return reportText(j);
}

std::string writeIntegrationOutputs(const laser::CarmenLog& log, const IntegrationResult& result,
                                    const IntegrationReport& report, const std::string& dir,
                                    const SegmentMergeOptions& merge, const VoteGridOptions& grid_options,
                                    const std::vector<std::pair<std::string, std::string>>& extra_files) {
  merge.validate();  // before any file is written
  for (const auto& [name, content] : extra_files)
    if (std::find(kIntegrationFiles.begin(), kIntegrationFiles.end(), name) == kIntegrationFiles.end())
      throw InvalidArgument("writeIntegrationOutputs: '" + name + "' is not one of the output set's names");
  // The whole set goes into a temporary folder beside `dir`, swapped in at the end.
  OutputFolder folder(dir, std::vector<std::string>(kIntegrationFiles.begin(), kIntegrationFiles.end()));
  const std::filesystem::path d(folder.path(""));

  const std::vector<double> stamps = scanStamps(log);
  Trajectory traj;
  for (std::size_t k = 0; k < result.poses.size(); ++k) traj.push_back({stamps[k], result.poses[k]});
  writeTum(traj, (d / "trajectory.tum").string());

  const VoteGrid grid = buildVoteGrid(result.maps, result.poses, grid_options);
  writeMapServer(grid, (d / "map.yaml").string(), "map.pgm");
  writeMapPng(grid, result.poses, (d / "map.png").string());
  const std::string png = (std::filesystem::path(dir) / "map.png").string();

  const std::vector<Segment> raw = worldSegments(result.maps, result.poses);
  const auto t0 = std::chrono::steady_clock::now();
  const SegmentMergeResult map = mergeSegmentsWithSupport(raw, merge);
  const double merge_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  IntegrationReport full = report;
  full.map_raw_segments = raw.size();
  full.map_segments = map.segments.size();
  full.map_merge_seconds = merge_seconds;

  const std::string segments_txt = (d / "segments.txt").string();
  if (!map.segments.empty()) {
    char options[160];
    std::snprintf(options, sizeof options,
                  "merge: max_angle %.2f deg, max_distance %.3f m, max_gap %.3f m, min_support %zu", radToDeg(merge.max_angle), merge.max_distance, merge.max_gap, merge.min_support);
    const std::string comment = std::to_string(map.segments.size()) + " segments merged from " +
                                std::to_string(raw.size()) + " raw segments of " +
                                std::to_string(result.poses.size()) + " scans of " + report.dataset +
                                ", at the estimated poses\n" + options;
    writeSegmentMap(segments_txt, map.segments, comment);
  }  // else no segments.txt: the new set replaces the folder whole, so none of an earlier run remains

  // The merged map, not every scan's segments: one line per wall reads better and keeps the file
  // small.
  SvgPicture svg;
  svg.segments(map.segments, "#2c3e50", 0.04);
  std::vector<Segment> path;
  for (std::size_t k = 1; k < result.poses.size(); ++k)
    path.push_back({result.poses[k - 1].translation(), result.poses[k].translation()});
  svg.segments(path, "#2471a3", 0.05);
  {
    // Above the top-left of what is drawn (the poses include the first one, at the origin).
    double xmin = 0, ymax = 0;
    for (const Pose2& p : result.poses) xmin = std::min(xmin, p.x), ymax = std::max(ymax, p.y);
    for (const Segment& s : map.segments)
      xmin = std::min({xmin, s.a.x(), s.b.x()}), ymax = std::max({ymax, s.a.y(), s.b.y()});
    char caption[160];
    std::snprintf(caption, sizeof caption, "%zu merged segments from %zu raw segments (%zu scans)",
                  map.segments.size(), raw.size(), result.poses.size());
    svg.text({xmin, ymax + 0.4}, caption);
  }
  writeFileAtomically((d / "segments.svg").string(), svg.str(20.0));

  writeFileAtomically((d / "report.json").string(), reportJson(full));
  for (const auto& [name, content] : extra_files) writeFileAtomically((d / name).string(), content);
  folder.commit();
  return png;
}

}  // namespace selfloc
