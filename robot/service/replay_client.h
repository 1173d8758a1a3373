#pragma once
// The robot layer of the live service: `selfloc replay` streams a laser log to a server as live
// robots would (one Localize stream per robot, one connection each), collects the answers and scores
// them against the log's reference poses. The map the server serves has its own frame, so the
// estimates are compared after the rigid SE(2) alignment ATE uses (robot/trajectory.h), fitted over
// every frame answered with a pose.
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "engine/geometry/pose2.h"
#include "sensors/laser/carmen_log.h"

namespace selfloc::service {

struct ReplayOptions {
  std::string target = "127.0.0.1:50051";
  // Pace: rate > 0 sends at `rate` times the log's recorded rate (its stamps); hz > 0 at a fixed
  // `hz` frames per second; neither: as fast as possible, each frame sent when the previous one is
  // answered.
  double rate = 0.0;
  double hz = 0.0;
  std::size_t robots = 1;
  std::size_t frames = 0;  // per robot, 0: the whole log
  // Spread the robots' first frames over one frame period (robots are not synchronized), or over
  // start_spread_s seconds when > 0 (robots that do not all boot at the same instant).
  bool stagger = true;
  double start_spread_s = 0.0;
  // Kidnapping: after sending log frame `skip_at`, jump `skip_count` frames ahead. The odometry is
  // re-based so that it shows no motion over the jump (the robot was carried).
  std::optional<std::size_t> skip_at;
  std::size_t skip_count = 0;
  double connect_timeout_s = 10.0;  // wait this long for the server's health check to say SERVING
  double answer_timeout_s = 30.0;   // a stream that gets no answer for this long is given up
  // A frame counts as localized when its aligned position is within this of the reference (metres):
  // the kidnap recovery and the first fix are counted with it.
  double fix_tolerance_m = 0.3;
  void validate() const;  // throws InvalidArgument
};

struct FrameRecord {
  std::size_t robot = 0;
  std::size_t log_index = 0;     // scan index in the log
  std::size_t sent_index = 0;    // 0, 1, 2, ... per robot
  bool answered = false;
  std::string kind;              // tracked | relocalized | lost | error
  std::string error;             // the error message, for kind error
  bool has_pose = false;
  Pose2 pose;                    // the answer, map frame
  double latency_ms = 0.0;       // client-side, send to answer
  double server_ms = 0.0;
  double confidence = 0.0;
  double trans_err_m = -1.0;     // after alignment; -1 without a pose
  double rot_err_deg = -1.0;
};

struct ReplayReport {
  std::string log, target;
  std::size_t robots = 0, frames_sent = 0, frames_answered = 0, dropped = 0, errors = 0;
  std::size_t tracked = 0, relocalized = 0, lost = 0;
  double p50_ms = 0, p90_ms = 0, p99_ms = 0, max_ms = 0;
  double median_trans_err_m = 0, median_rot_err_deg = 0, ate_rmse_m = 0;
  std::size_t posed = 0;  // frames answered with a pose (tracked or relocalized)
  // Largest over the robots: the sent index of the first frame localized within fix_tolerance_m
  // (-1 when a robot never was); after a kidnap, the frames from the jump to the first localized one.
  long first_fix_frame = -1;
  long kidnap_recovery_frames = -1;
  // The errors counted from the first fix on (the target's "after the first relocalization").
  double median_trans_err_after_fix_m = 0;
  double seconds = 0, fps = 0;
  std::vector<std::string> stream_errors;  // a stream that ended with a gRPC error
  Pose2 alignment;  // map frame -> log frame
  std::vector<FrameRecord> frames;
};

// Streams the log (its FLASER scans with their odometry) and scores the answers. Throws
// InvalidArgument for bad options, IoError when the server does not answer its health check within
// connect_timeout_s. Per-frame errors and streams cut short are reported, not thrown.
ReplayReport replayLog(const laser::CarmenLog& log, const ReplayOptions& options,
                       const std::function<void(std::size_t done, std::size_t total)>& progress = {});

std::string replayJson(const ReplayReport& report, bool with_frames);

// grpc.health.v1 Check of `target` (service ""), waiting up to `timeout_s`: true when SERVING.
bool waitForServing(const std::string& target, double timeout_s);

}  // namespace selfloc::service
