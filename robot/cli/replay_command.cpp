#include "robot/cli/replay_command.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>

#include "engine/error.h"
#include "robot/io/atomic_file.h"
#include "robot/cli/progress.h"
#include "robot/service/replay_client.h"
#include "sensors/laser/carmen_log.h"

namespace selfloc::cli {

int runReplayCommand(int argc, char** argv) {
  service::ReplayOptions o;
  std::string log_path, json_path, skip;
  bool frames_json = false, no_stagger = false, skip_bad = false;
  CLI::App app{
      "Streams a CARMEN laser log into a running `selfloc serve` as live robots would: one Localize\n"
      "stream (and connection) per robot, every FLASER scan with its odometry as a frame. Prints the\n"
      "frames sent and answered, the latency percentiles (client side, send to answer) and the pose\n"
      "errors against the log's reference poses after the rigid SE(2) alignment of ATE (the map has\n"
      "its own frame). --json FILE writes robots, frames_sent, frames_answered, dropped, errors,\n"
      "p50_ms, p90_ms, p99_ms, median_trans_err_m, median_rot_err_deg, first_fix_frame,\n"
      "kidnap_recovery_frames and more.",
      "selfloc replay"};
  app.add_option("LOG", log_path, "the log (plain or gzip)")->required();
  app.add_option("--to", o.target, "the server, HOST:PORT")->capture_default_str();
  auto* rate = app.add_option("--rate", o.rate, "send at R times the log's recorded rate");
  app.add_option("--hz", o.hz, "send at F frames per second (default, with neither: as fast as possible, "
                                 "each frame when the previous is answered)")
      ->excludes(rate);
  app.add_option("--robots", o.robots, "robots streaming the log at once")->capture_default_str();
  app.add_option("--frames", o.frames, "at most N frames per robot (0: the whole log)")->capture_default_str();
  app.add_option("--skip-ahead", skip,
                 "AT:COUNT: after log frame AT jump COUNT frames ahead with the odometry unchanged (a kidnap)");
  app.add_option("--start-spread", o.start_spread_s,
                 "start the robots spread over this many seconds (0: over one frame period)")
      ->capture_default_str();
  app.add_flag("--no-stagger", no_stagger, "start every robot at once instead of spread over one period");
  app.add_option("--json", json_path, "write the figures as JSON");
  app.add_flag("--frames-json", frames_json, "with --json: every frame's answer too");
  app.add_option("--timeout", o.answer_timeout_s, "give a stream up after this many seconds without an answer")
      ->capture_default_str();
  app.add_flag("--skip-bad-lines", skip_bad, "skip malformed log lines instead of failing");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  o.stagger = !no_stagger;
  if (!skip.empty()) {
    const auto colon = skip.find(':');
    try {
      if (colon == std::string::npos) throw std::invalid_argument("no colon");
      std::size_t used = 0;
      const long at = std::stol(skip.substr(0, colon), &used);
      if (used != colon) throw std::invalid_argument("AT");
      const long count = std::stol(skip.substr(colon + 1), &used);
      if (used != skip.size() - colon - 1 || at < 0 || count < 1) throw std::invalid_argument("COUNT");
      o.skip_at = static_cast<std::size_t>(at);
      o.skip_count = static_cast<std::size_t>(count);
    } catch (const std::logic_error&) {
      throw InvalidArgument("--skip-ahead must be AT:COUNT with AT >= 0 and COUNT >= 1, got '" + skip + "'");
    }
  }
  laser::ReadOptions ro;
  ro.skip_bad_lines = skip_bad;
  const laser::CarmenLog log = laser::readCarmenLog(log_path, ro);
  std::unique_ptr<ProgressBar> bar;
  const service::ReplayReport r = service::replayLog(log, o, [&](std::size_t done, std::size_t total) {
    if (!bar) bar = std::make_unique<ProgressBar>("frames", total);
    bar->update(done);
  });
  bar.reset();
  std::printf("robots      %zu, %zu frames sent, %zu answered, %zu dropped, %zu errors (%.1f s, %.1f frames/s)\n",
              r.robots, r.frames_sent, r.frames_answered, r.dropped, r.errors, r.seconds, r.fps);
  std::printf("answers     %zu tracked, %zu relocalized, %zu lost\n", r.tracked, r.relocalized, r.lost);
  std::printf("latency     p50 %.2f ms  p90 %.2f ms  p99 %.2f ms  max %.2f ms (send to answer)\n", r.p50_ms, r.p90_ms,
              r.p99_ms, r.max_ms);
  std::printf("error       median %.4f m / %.3f deg, ATE %.4f m over %zu posed frames (aligned: x=%.3f y=%.3f "
              "theta=%.2f deg)\n",
              r.median_trans_err_m, r.median_rot_err_deg, r.ate_rmse_m, r.posed, r.alignment.x, r.alignment.y,
              radToDeg(r.alignment.theta));
  std::printf("first fix   frame %ld (worst robot; median error from it on %.4f m)\n", r.first_fix_frame,
              r.median_trans_err_after_fix_m);
  if (o.skip_at) std::printf("kidnap      relocalized %ld frame(s) after the jump\n", r.kidnap_recovery_frames);
  for (const auto& e : r.stream_errors) std::printf("stream      %s\n", e.c_str());
  if (!json_path.empty()) {
    writeFileAtomically(json_path, service::replayJson(r, frames_json));
    std::printf("wrote %s\n", json_path.c_str());
  }
  return 0;
}

}  // namespace selfloc::cli
