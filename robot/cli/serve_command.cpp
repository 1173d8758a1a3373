#include "robot/cli/serve_command.h"

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <pthread.h>

#include "engine/error.h"
#include "robot/config/frontends.h"
#include "robot/service/localization_server.h"
#include "robot/service/service_map.h"

namespace selfloc::cli {

int parseServeArguments(int argc, char** argv, ServeArguments& out) {
  service::ServerOptions& o = out.options;
  std::string& map_path = out.map_path;
  std::string& name = out.name;
  CLI::App app{
      "Serves live localization over gRPC (robot/service/selfloc.proto): each robot opens a Localize\n"
      "stream of frames (a laser scan with its stamp and odometry) and gets one pose estimate per frame:\n"
      "tracked (odometry prior + point-to-line matching on the map's walls) or relocalized (the voting\n"
      "localizer of paper section 2.4, at start-up and whenever tracking is lost). Also: Relocalize\n"
      "(one frame, no track), GetMetrics (counts, fps, latency percentiles) and the standard\n"
      "grpc.health.v1 health check. A bad frame is answered with kind ERROR and code 3\n"
      "(INVALID_ARGUMENT), the stream stays up. SIGINT / SIGTERM: frames in flight are answered, then\n"
      "the server exits (status 0) after printing its counts.",
      "selfloc serve"};
  app.add_option("--map", map_path,
                 "the map: a ROS map_server YAML (as `selfloc integrate` writes it, or any tool's) or a\n"
                 "selfloc segment map (segments.txt); loaded once, read-only, shared by all robots")
      ->required();
  app.add_option("--listen", o.listen, "HOST:PORT to listen on (port 0: a free one, printed)")->capture_default_str();
  app.add_option("--threads", o.threads, "frames tracked at once (0: all cores)")
      ->capture_default_str();
  app.add_option("--relocalize-threads", o.relocalize_threads,
                 "threads for relocalizations (and the voting localizer's), at a lower OS priority than tracking")
      ->capture_default_str();
  CLI::Option* scans_opt = app.add_option("--relocalize-scans", o.tracker.relocalize_scans,
                 "frames since the track was lost that a relocalization localizes together (by odometry)")
      ->capture_default_str();
  CLI::Option* min_scans_opt = app.add_option("--relocalize-min-scans", o.tracker.relocalize_min_scans,
                 "frames (with odometry) seen before a relocalization is tried")
      ->capture_default_str();
  CLI::Option* confidence_opt = app.add_option("--relocalize-min-confidence", o.tracker.relocalize_min_confidence,
                 "a relocalization less sure than this waits for the next frame (until --relocalize-scans)")
      ->capture_default_str();
  CLI::Option* inliers_opt = app.add_option("--track-min-inliers", o.tracker.min_inliers,
                 "fraction of a frame's returns on the map's walls for it to count as tracked")
      ->capture_default_str();
  bool sync = false;
  app.add_flag("--sync-relocalize", sync,
               "a frame that needs relocalizing waits for it (default: it waits only when no other\n"
               "relocalization is queued or running; otherwise it is answered LOST at once, the\n"
               "relocalization runs in the background and the first frame tracked from it says RELOCALIZED)");
  bool never_wait = false;
  app.add_flag("--background-relocalize", never_wait,
               "never wait for a relocalization, even when the relocalization threads are idle");
  app.add_option("--name", name, "the map's name frames may give (Frame.map); default: the file's stem");
  app.add_option("--max-frame-bytes", o.max_frame_bytes, "larger frames are answered INVALID_ARGUMENT")
      ->capture_default_str();
  app.add_option("--max-rays", o.max_rays, "scans with more rays are answered INVALID_ARGUMENT")->capture_default_str();
  app.add_option("--grace", o.shutdown_grace_s, "seconds to finish in-flight frames on shutdown")->capture_default_str();
  std::string config_path;
  app.add_option("--config", config_path,
                 "YAML configuration (section service: the map and the tracking; robot/config/defaults.yaml "
                 "lists every key); the options given here override it");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  // The file's service section is the base; the tracking options given on the command line win.
  {
    const service::ServerOptions parsed = o;
    const config::Configuration cfg = config::configurationOrDefaults(config_path);
    const config::ServiceSection& sec = config::frontEnds(cfg).service;
    try {
      config::validateServiceSection(sec);
    } catch (const InvalidArgument& e) {
      throw ParseError(config_path.empty() ? "the defaults" : config_path, 0, e.what());
    }
    o.map = sec.map;
    o.tracker = sec.tracker;
    if (scans_opt->count()) o.tracker.relocalize_scans = parsed.tracker.relocalize_scans;
    if (min_scans_opt->count()) o.tracker.relocalize_min_scans = parsed.tracker.relocalize_min_scans;
    if (confidence_opt->count()) o.tracker.relocalize_min_confidence = parsed.tracker.relocalize_min_confidence;
    if (inliers_opt->count()) o.tracker.min_inliers = parsed.tracker.min_inliers;
  }
  // The voting localizer runs on the relocalization threads' priority only if it has no helpers of
  // its own: oneTBB's workers would compete with tracking at full priority.
  o.map.localizer.threads = o.relocalize_threads;
  o.relocalize_async = !sync;
  o.relocalize_wait_when_idle = !never_wait;
  if (name.empty()) name = std::filesystem::path(map_path).stem().string();
  return -1;
}

int runServeCommand(int argc, char** argv) {
  ServeArguments args;
  if (const int rc = parseServeArguments(argc, argv, args); rc >= 0) return rc;
  const service::ServerOptions& o = args.options;
  const std::string& map_path = args.map_path;
  const std::string& name = args.name;

  // The signals are taken by sigwait below, not by a handler: gRPC's threads inherit the mask.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  std::fprintf(stderr, "selfloc serve: loading %s\n", map_path.c_str());
  auto map = service::loadServiceMap(map_path, o.map);
  std::fprintf(stderr, "selfloc serve: map '%s': %zu wall segments, %zu wall points (%zu in the point map), %.2f s\n",
               name.c_str(), map->segments.size(), map->wall_points, map->points->size(), map->load_seconds);
  service::LocalizationServer server(map, o, name);
  std::printf("serving %s on %s\n", map_path.c_str(), server.address().c_str());
  std::fflush(stdout);
  int sig = 0;
  sigwait(&signals, &sig);
  std::fprintf(stderr, "selfloc serve: %s: shutting down\n", sig == SIGINT ? "SIGINT" : "SIGTERM");
  server.shutdown();
  server.wait();
  const service::ServerCounts c = server.counts();
  std::printf("served %llu frames to %llu sessions (%llu tracked, %llu relocalized, %llu lost, %llu errors); "
              "p50 %.2f ms, p99 %.2f ms\n",
              static_cast<unsigned long long>(c.frames), static_cast<unsigned long long>(c.sessions_total),
              static_cast<unsigned long long>(c.tracked), static_cast<unsigned long long>(c.relocalized),
              static_cast<unsigned long long>(c.lost), static_cast<unsigned long long>(c.errors), c.latency.p50_ms,
              c.latency.p99_ms);
  return 0;
}

}  // namespace selfloc::cli
