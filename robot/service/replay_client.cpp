#include "robot/service/replay_client.h"

#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "engine/error.h"
#include "robot/service/frame_convert.h"
#include "robot/service/health.grpc.pb.h"
#include "robot/service/latency_stats.h"
#include "robot/service/selfloc.grpc.pb.h"
#include "robot/io/trajectory.h"

namespace selfloc::service {
namespace {

using Clock = std::chrono::steady_clock;

std::shared_ptr<grpc::Channel> channelTo(const std::string& target, bool own_connection) {
  grpc::ChannelArguments args;
  // Each robot is its own client: its own connection, not one shared by every channel of the process.
  if (own_connection) args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  args.SetMaxReceiveMessageSize(16 << 20);
  return grpc::CreateCustomChannel(target, grpc::InsecureChannelCredentials(), args);
}

const char* kindOf(v1::EstimateKind k) {
  switch (k) {
    case v1::TRACKED: return "tracked";
    case v1::RELOCALIZED: return "relocalized";
    case v1::LOST: return "lost";
    case v1::ERROR: return "error";
    default: return "unspecified";
  }
}

// The log indices a robot sends, in order (the kidnap jump included), and the sent index of the
// first frame after the jump (0 when there is none).
std::vector<std::size_t> schedule(const laser::CarmenLog& log, const ReplayOptions& o, std::size_t* jump_at) {
  std::vector<std::size_t> idx;
  *jump_at = 0;
  for (std::size_t i = 0; i < log.scans.size(); ++i) {
    if (o.frames > 0 && idx.size() >= o.frames) break;
    idx.push_back(i);
    if (o.skip_at && i == *o.skip_at && o.skip_count > 0) {
      i += o.skip_count;
      *jump_at = idx.size();
    }
  }
  return idx;
}

struct RobotRun {
  std::vector<FrameRecord> records;
  std::vector<Clock::time_point> sent;
  std::vector<bool> was_sent;  // written by the robot's thread only, read after it is joined
  std::string stream_error;
};

}  // namespace

void ReplayOptions::validate() const {
  if (target.empty()) throw InvalidArgument("--to must be HOST:PORT");
  if (!(rate >= 0) || !(hz >= 0) || !std::isfinite(rate) || !std::isfinite(hz))
    throw InvalidArgument("--rate and --hz must be >= 0");
  if (rate > 0 && hz > 0) throw InvalidArgument("--rate and --hz exclude each other");
  if (robots < 1 || robots > 1000) throw InvalidArgument("--robots must be in [1, 1000]");
  if (!(connect_timeout_s > 0) || !(answer_timeout_s > 0)) throw InvalidArgument("timeouts must be > 0");
  if (!(start_spread_s >= 0)) throw InvalidArgument("--start-spread must be >= 0");
  if (!(fix_tolerance_m > 0)) throw InvalidArgument("fix tolerance must be > 0");
}

bool waitForServing(const std::string& target, double timeout_s) {
  auto stub = grpc::health::v1::Health::NewStub(channelTo(target, false));
  using Wall = std::chrono::system_clock;  // gRPC deadlines are wall-clock time points
  const auto deadline = Wall::now() + std::chrono::duration_cast<Wall::duration>(std::chrono::duration<double>(timeout_s));
  while (Wall::now() < deadline) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::min(deadline, Wall::now() + std::chrono::seconds(1)));
    ctx.set_wait_for_ready(true);
    grpc::health::v1::HealthCheckRequest req;
    grpc::health::v1::HealthCheckResponse resp;
    if (stub->Check(&ctx, req, &resp).ok() && resp.status() == grpc::health::v1::HealthCheckResponse::SERVING)
      return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

ReplayReport replayLog(const laser::CarmenLog& log, const ReplayOptions& o,
                       const std::function<void(std::size_t, std::size_t)>& progress) {
  o.validate();
  if (o.skip_at && *o.skip_at >= log.scans.size())
    throw InvalidArgument("--skip-ahead AT = " + std::to_string(*o.skip_at) + " is beyond the log's " +
                          std::to_string(log.scans.size()) + " scans");
  if (!waitForServing(o.target, o.connect_timeout_s))
    throw IoError("no localization server answers SERVING at " + o.target + " (waited " +
                  std::to_string(o.connect_timeout_s) + " s)");
  std::size_t jump_at = 0;
  const std::vector<std::size_t> idx = schedule(log, o, &jump_at);
  const std::size_t n = idx.size();

  // The frames, shared read-only by the robots. Across a kidnap the odometry is moved so that the
  // first frame after the jump reads the same as the last before it.
  std::vector<v1::Frame> frames;
  std::vector<double> offset_s(n, 0.0);  // send times relative to the first frame
  Pose2 rebase;
  double period = 0.1;
  if (log.scans.size() > 1)
    period = std::clamp((log.scans.back().stamp - log.scans.front().stamp) / static_cast<double>(log.scans.size() - 1),
                        1e-3, 1.0);
  for (std::size_t s = 0; s < n; ++s) {
    if (jump_at > 0 && s == jump_at)
      rebase = log.scans[idx[s - 1]].odom * log.scans[idx[s]].odom.inverse();
    laser::LogScan scan = log.scans[idx[s]];
    scan.odom = rebase * scan.odom;
    frames.push_back(toProto(scan, s));
    if (s > 0) {
      double dt = o.hz > 0 ? 1.0 / o.hz : period;
      if (o.rate > 0) {
        const double d = log.scans[idx[s]].stamp - log.scans[idx[s - 1]].stamp;
        dt = (s == jump_at || !(d >= 0) || d > 2.0 ? period : d) / o.rate;
      }
      offset_s[s] = offset_s[s - 1] + dt;
    }
  }
  const bool lockstep = !(o.rate > 0) && !(o.hz > 0);
  const double first_period = o.hz > 0 ? 1.0 / o.hz : (o.rate > 0 ? period / o.rate : 0.0);

  std::vector<RobotRun> runs(o.robots);
  std::mutex mu;
  std::condition_variable cv;
  std::size_t answered_total = 0;
  std::atomic<std::size_t> finished_robots{0};
  const auto t_start = Clock::now();
  std::vector<std::thread> threads;
  for (std::size_t k = 0; k < o.robots; ++k) {
    threads.emplace_back([&, k] {
      RobotRun& run = runs[k];
      run.records.resize(n);
      run.sent.resize(n);
      run.was_sent.assign(n, false);
      for (std::size_t s = 0; s < n; ++s) {
        run.records[s].robot = k;
        run.records[s].log_index = idx[s];
        run.records[s].sent_index = s;
      }
      auto stub = v1::Localization::NewStub(channelTo(o.target, true));
      grpc::ClientContext ctx;
      auto stream = stub->Localize(&ctx);
      std::size_t answered = 0;
      Clock::time_point last_answer = Clock::now();
      bool reader_done = false;
      std::thread reader([&] {
        v1::Estimate e;
        while (stream->Read(&e)) {
          const auto now = Clock::now();
          std::lock_guard lock(mu);
          last_answer = now;
          const std::size_t s = e.sequence();
          if (s < n && !run.records[s].answered) {
            FrameRecord& r = run.records[s];
            r.answered = true;
            r.kind = kindOf(e.kind());
            if (e.kind() == v1::ERROR) r.error = e.error().message();
            r.has_pose = e.has_pose();
            if (r.has_pose) r.pose = fromProto(e.pose());
            r.latency_ms = std::chrono::duration<double, std::milli>(now - run.sent[s]).count();
            r.server_ms = e.server_ms();
            r.confidence = e.confidence();
            ++answered;
            ++answered_total;
          }
          cv.notify_all();
        }
        std::lock_guard lock(mu);
        reader_done = true;
        cv.notify_all();
      });
      const auto t0 = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                                         o.stagger ? (o.start_spread_s > 0 ? o.start_spread_s : first_period) * static_cast<double>(k) /
                                                       static_cast<double>(o.robots)
                                                 : 0.0));
      bool ok = true;
      for (std::size_t s = 0; s < n && ok; ++s) {
        if (lockstep) {
          std::unique_lock lock(mu);
          const bool got = cv.wait_for(lock, std::chrono::duration<double>(o.answer_timeout_s),
                                       [&] { return answered >= s || reader_done; });
          if (!got || reader_done) break;
        } else {
          std::this_thread::sleep_until(t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(offset_s[s])));
        }
        {
          std::lock_guard lock(mu);
          run.sent[s] = Clock::now();
        }
        ok = stream->Write(frames[s]);
        if (ok) run.was_sent[s] = true;
      }
      stream->WritesDone();
      {
        // Every answer, or no answer for answer_timeout_s: then the stream is given up.
        std::unique_lock lock(mu);
        for (;;) {
          if (reader_done) break;
          if (cv.wait_for(lock, std::chrono::milliseconds(100), [&] { return reader_done; })) break;
          if (Clock::now() - last_answer > std::chrono::duration<double>(o.answer_timeout_s)) {
            ctx.TryCancel();
            break;
          }
        }
      }
      reader.join();
      const grpc::Status st = stream->Finish();
      if (!st.ok() && st.error_code() != grpc::StatusCode::OK)
        run.stream_error = "robot " + std::to_string(k) + ": " + std::to_string(st.error_code()) + " " + st.error_message();
      ++finished_robots;
    });
  }
  if (progress) {
    const std::size_t total = n * o.robots;
    while (finished_robots < o.robots) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      std::size_t done;
      {
        std::lock_guard lock(mu);
        done = answered_total;
      }
      progress(done, total);
    }
  }
  for (auto& t : threads) t.join();
  const double seconds = std::chrono::duration<double>(Clock::now() - t_start).count();

  ReplayReport rep;
  rep.log = log.path;
  rep.target = o.target;
  rep.robots = o.robots;
  rep.seconds = seconds;
  std::vector<double> latency;
  for (std::size_t k = 0; k < o.robots; ++k) {
    RobotRun& run = runs[k];
    if (!run.stream_error.empty()) rep.stream_errors.push_back(run.stream_error);
    for (std::size_t s = 0; s < n; ++s) {
      FrameRecord& r = run.records[s];
      if (!run.was_sent[s]) continue;
      ++rep.frames_sent;
      if (!r.answered) continue;
      ++rep.frames_answered;
      latency.push_back(r.latency_ms);
      if (r.kind == "error") ++rep.errors;
      if (r.kind == "tracked") ++rep.tracked;
      if (r.kind == "relocalized") ++rep.relocalized;
      if (r.kind == "lost") ++rep.lost;
    }
  }
  rep.dropped = rep.frames_sent - rep.frames_answered;
  rep.fps = seconds > 0 ? static_cast<double>(rep.frames_answered) / seconds : 0.0;
  if (!latency.empty()) {
    rep.p50_ms = percentile(latency, 0.5);
    rep.p90_ms = percentile(latency, 0.9);
    rep.p99_ms = percentile(latency, 0.99);
    rep.max_ms = *std::max_element(latency.begin(), latency.end());
  }

  // Errors after the alignment: fitted on every tracked / relocalized answer, then again on those
  // within 1 m of the first fit (a wrong relocalization must not bend the frame).
  std::vector<FrameRecord*> posed;
  for (RobotRun& run : runs)
    for (FrameRecord& r : run.records)
      if (r.answered && r.has_pose && (r.kind == "tracked" || r.kind == "relocalized")) posed.push_back(&r);
  rep.posed = posed.size();
  if (posed.size() >= 2) {
    auto fit = [&](double gate) {
      std::vector<Vec2> est, ref;
      for (FrameRecord* r : posed) {
        const Vec2 e = r->pose.translation(), g = log.scans[r->log_index].pose.translation();
        if (gate > 0 && (rep.alignment.apply(e) - g).norm() > gate) continue;
        est.push_back(e);
        ref.push_back(g);
      }
      if (est.size() >= 2) rep.alignment = alignSE2(est, ref);
    };
    fit(0);
    fit(1.0);
    fit(0.3);
    std::vector<double> te, re, sq;
    for (FrameRecord* r : posed) {
      const Pose2 aligned = rep.alignment * r->pose;
      const Pose2& g = log.scans[r->log_index].pose;
      r->trans_err_m = std::hypot(aligned.x - g.x, aligned.y - g.y);
      r->rot_err_deg = radToDeg(std::abs(wrapAngle(aligned.theta - g.theta)));
      te.push_back(r->trans_err_m);
      re.push_back(r->rot_err_deg);
      sq.push_back(r->trans_err_m * r->trans_err_m);
    }
    rep.median_trans_err_m = percentile(te, 0.5);
    rep.median_rot_err_deg = percentile(re, 0.5);
    double sum = 0;
    for (double v : sq) sum += v;
    rep.ate_rmse_m = std::sqrt(sum / static_cast<double>(sq.size()));
    std::vector<double> after;
    for (RobotRun& run : runs) {
      long first = -1, recovered = -1;
      for (const FrameRecord& r : run.records) {
        const bool fix = r.trans_err_m >= 0 && r.trans_err_m <= o.fix_tolerance_m;
        if (fix && first < 0) first = static_cast<long>(r.sent_index);
        if (first >= 0 && r.trans_err_m >= 0) after.push_back(r.trans_err_m);
        if (fix && jump_at > 0 && recovered < 0 && r.sent_index >= jump_at)
          recovered = static_cast<long>(r.sent_index - jump_at) + 1;
      }
      rep.first_fix_frame = (first < 0 || rep.first_fix_frame == -2) ? -2 : std::max(rep.first_fix_frame, first);
      if (jump_at > 0)
        rep.kidnap_recovery_frames =
            (recovered < 0 || rep.kidnap_recovery_frames == -2) ? -2 : std::max(rep.kidnap_recovery_frames, recovered);
    }
    if (rep.first_fix_frame == -2) rep.first_fix_frame = -1;
    if (rep.kidnap_recovery_frames == -2) rep.kidnap_recovery_frames = -1;
    if (!after.empty()) rep.median_trans_err_after_fix_m = percentile(after, 0.5);
  }
  for (RobotRun& run : runs)
    for (FrameRecord& r : run.records) rep.frames.push_back(r);
  return rep;
}

std::string replayJson(const ReplayReport& r, bool with_frames) {
  nlohmann::json j;
  j["log"] = r.log;
  j["target"] = r.target;
  j["robots"] = r.robots;
  j["frames_sent"] = r.frames_sent;
  j["frames_answered"] = r.frames_answered;
  j["dropped"] = r.dropped;
  j["errors"] = r.errors;
  j["tracked"] = r.tracked;
  j["relocalized"] = r.relocalized;
  j["lost"] = r.lost;
  j["p50_ms"] = r.p50_ms;
  j["p90_ms"] = r.p90_ms;
  j["p99_ms"] = r.p99_ms;
  j["max_ms"] = r.max_ms;
  j["median_trans_err_m"] = r.median_trans_err_m;
  j["median_rot_err_deg"] = r.median_rot_err_deg;
  j["median_trans_err_after_fix_m"] = r.median_trans_err_after_fix_m;
  j["ate_rmse_m"] = r.ate_rmse_m;
  j["posed"] = r.posed;
  j["first_fix_frame"] = r.first_fix_frame;
  j["kidnap_recovery_frames"] = r.kidnap_recovery_frames;
  j["seconds"] = r.seconds;
  j["fps"] = r.fps;
  j["alignment"] = {r.alignment.x, r.alignment.y, r.alignment.theta};
  j["stream_errors"] = r.stream_errors;
  if (with_frames) {
    nlohmann::json fs = nlohmann::json::array();
    for (const FrameRecord& f : r.frames) {
      nlohmann::json x{{"robot", f.robot},     {"log_index", f.log_index}, {"sent_index", f.sent_index},
                       {"answered", f.answered}, {"kind", f.kind},         {"latency_ms", f.latency_ms},
                       {"server_ms", f.server_ms}, {"confidence", f.confidence}, {"trans_err_m", f.trans_err_m}, {"rot_err_deg", f.rot_err_deg}};
      if (f.has_pose) x["pose"] = {f.pose.x, f.pose.y, f.pose.theta};
      if (!f.error.empty()) x["error"] = f.error;
      fs.push_back(x);
    }
    j["frames"] = fs;
  }
  return j.dump(2) + "\n";
}

}  // namespace selfloc::service
