#include "robot/integration_outputs.h"

#include <filesystem>

#include "engine/error.h"
#include "robot/atomic_file.h"
#include "robot/json_writer.h"
#include "robot/map_io.h"
#include "robot/svg.h"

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

IntegrationReport reportOf(const laser::CarmenLog& log, const IntegrationResult& result, bool odometry,
                           bool has_reference) {
  IntegrationReport r;
  r.dataset = std::filesystem::path(log.path).filename().string();
  r.scans = result.poses.size();
  r.seconds = result.seconds;
  r.fallbacks = result.fallbacks;
  r.loops = result.loops;
  r.odometry = odometry;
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
  JsonWriter w;
  w.beginObject()
      .field("protocol", "P3 integrate")
      .field("dataset", r.dataset)
      .field("scans", r.scans)
      .field("seconds", r.seconds)
      .field("scans_per_s", r.seconds > 0 ? static_cast<double>(r.scans) / r.seconds : 0.0)
      .field("fallbacks", r.fallbacks)
      .field("odometry", r.odometry)
      .field("loop_closure", r.loop_closure)
      .field("loop_edges", r.loops);
  if (r.errors) writeErrorFields(w, *r.errors);
  if (r.map_free_iou) w.field("map_free_iou", *r.map_free_iou);
  w.endObject();
  return w.str();
}

std::string writeIntegrationOutputs(const laser::CarmenLog& log, const IntegrationResult& result,
                                    const IntegrationReport& report, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw IoError("cannot create " + dir + ": " + ec.message());
  const std::filesystem::path d(dir);

  const std::vector<double> stamps = scanStamps(log);
  Trajectory traj;
  for (std::size_t k = 0; k < result.poses.size(); ++k) traj.push_back({stamps[k], result.poses[k]});
  writeTum(traj, (d / "trajectory.tum").string());

  const VoteGrid grid = buildVoteGrid(result.maps, result.poses);
  writeMapServer(grid, (d / "map.yaml").string(), "map.pgm");
  const std::string png = (d / "map.png").string();
  writeMapPng(grid, result.poses, png);

  SvgPicture svg;
  for (std::size_t k = 0; k < result.poses.size(); ++k) {
    std::vector<Segment> world;
    for (const Segment& s : result.maps[k].segments) world.push_back(s.transformed(result.poses[k]));
    svg.segments(world, "#2c3e50", 0.03);
  }
  std::vector<Segment> path;
  for (std::size_t k = 1; k < result.poses.size(); ++k)
    path.push_back({result.poses[k - 1].translation(), result.poses[k].translation()});
  svg.segments(path, "#2471a3", 0.05);
  writeFileAtomically((d / "segments.svg").string(), svg.str(20.0));

  writeFileAtomically((d / "report.json").string(), reportJson(report));
  return png;
}

}  // namespace selfloc
