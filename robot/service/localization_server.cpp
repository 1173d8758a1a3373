#include "robot/service/localization_server.h"

#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <map>
#include <thread>
#include <vector>

#include <sys/resource.h>
#include <unistd.h>

#include "engine/error.h"
#include "robot/service/frame_convert.h"
#include "robot/service/localization_session.h"
#include "robot/service/selfloc.grpc.pb.h"

namespace selfloc::service {
namespace {

using Clock = std::chrono::steady_clock;
using grpc::ByteBuffer;

constexpr int kInvalidArgument = static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT);
constexpr int kInternal = static_cast<int>(grpc::StatusCode::INTERNAL);

double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Frames are independent requests, not a data-parallel kernel: a FIFO served by a fixed set of
// threads keeps robots fair and bounds the CPU the server takes. (oneTBB's enqueue would do, but an
// arena nobody joins gets at most cores - 1 workers from the process-wide market.)
class FramePool {
 public:
  // `nice`: added to the threads' OS priority (Linux: per thread), > 0 for background work.
  explicit FramePool(int threads, int nice = 0) {
    const int n = threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    for (int i = 0; i < n; ++i)
      workers_.emplace_back([this, nice] {
        if (nice != 0) setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), nice);
        run();
      });
  }
  ~FramePool() { stop(); }
  int size() const { return static_cast<int>(workers_.size()); }
  void submit(std::function<void()> f) {
    {
      std::lock_guard lock(mu_);
      queue_.push_back(std::move(f));
    }
    cv_.notify_one();
  }
  // Runs what is queued, then joins the threads.
  void stop() {
    {
      std::lock_guard lock(mu_);
      if (stopping_) return;
      stopping_ = true;
    }
    cv_.notify_all();
    for (auto& w : workers_) w.join();
  }

 private:
  void run() {
    for (;;) {
      std::function<void()> f;
      {
        std::unique_lock lock(mu_);
        cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
        if (queue_.empty()) return;
        f = std::move(queue_.front());
        queue_.pop_front();
      }
      f();
    }
  }
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> queue_;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

void errorAnswer(v1::Estimate* e, int code, const std::string& message) {
  e->set_kind(v1::ERROR);
  e->mutable_error()->set_code(code);
  e->mutable_error()->set_message(message);
}

}  // namespace

class StreamReactor;

// A stream's background relocalization and its result, shared with the task that computes it.
struct Background {
  std::mutex mu;
  bool running = false, ready = false;
  std::optional<SessionEstimate> result;
  RelocalizationJob job;
};

struct LocalizationServer::Impl {
  using ServiceBase = v1::Localization::WithRawCallbackMethod_Localize<
      v1::Localization::WithCallbackMethod_Relocalize<v1::Localization::WithCallbackMethod_GetMetrics<v1::Localization::Service>>>;
  class Service final : public ServiceBase {
   public:
    explicit Service(Impl& impl) : impl_(impl) {}
    grpc::ServerBidiReactor<ByteBuffer, ByteBuffer>* Localize(grpc::CallbackServerContext* ctx) override;
    grpc::ServerUnaryReactor* Relocalize(grpc::CallbackServerContext* ctx, const v1::Frame* request,
                                         v1::Estimate* response) override;
    grpc::ServerUnaryReactor* GetMetrics(grpc::CallbackServerContext* ctx, const v1::MetricsRequest* request,
                                         v1::Metrics* response) override;

   private:
    Impl& impl_;
  };

  Impl(std::shared_ptr<const ServiceMap> m, ServerOptions o, std::string map_name)
      : map(std::move(m)),
        options(std::move(o)),
        pool(options.threads),
        relocalize_pool(options.relocalize_threads, 10),
        service(*this) {
    name.name = std::move(map_name);
    name.path = map->path;
  }

  // Answers one frame of a stream or of Relocalize: parse, check, localize. Never throws. With
  // `relocalize_later` (streams), a frame the session wants relocalized is not finished here: the
  // parsed frame goes to *relocalize_later and the caller calls finishRelocalization() on the
  // relocalization pool.
  void answer(const std::string* bytes, const v1::Frame* parsed, LocalizationSession* session, v1::Estimate* out,
              Clock::time_point received, std::optional<SessionFrame>* relocalize_later = nullptr,
              const std::shared_ptr<Background>& background = nullptr) {
    v1::Frame frame;
    const v1::Frame* f = parsed;
    if (!f) {
      if (bytes->size() > options.max_frame_bytes) {
        errorAnswer(out, kInvalidArgument,
                    "frame of " + std::to_string(bytes->size()) + " bytes exceeds the server's limit of " +
                        std::to_string(options.max_frame_bytes));
      } else if (!frame.ParseFromString(*bytes)) {
        errorAnswer(out, kInvalidArgument, "malformed frame: the bytes are not a selfloc.v1.Frame message");
      } else {
        f = &frame;
      }
    }
    if (f) {
      out->set_stamp(f->stamp());
      out->set_sequence(f->sequence());
      try {
        SessionFrame sf = fromProto(*f, name, options.max_rays);
        if (session && relocalize_later && options.relocalize_async && !waitForRelocalization(background)) {
          answerAsync(*session, sf, background, out);
        } else if (session && relocalize_later) {
          if (auto e = session->track(sf)) {
            toProto(*e, out);
          } else {
            *relocalize_later = std::move(sf);
            return;
          }
        } else if (session) {
          toProto(session->process(sf), out);
        } else if (auto r = relocalizeScan(*map, sf.scan, options.tracker)) {
          toProto(*r, out);
        } else {
          out->set_kind(v1::LOST);
        }
      } catch (const InvalidArgument& e) {
        errorAnswer(out, kInvalidArgument, e.what());
      } catch (const std::exception& e) {
        errorAnswer(out, kInternal, std::string("internal error: ") + e.what());
      }
    }
    record(out, received);
  }

  // Whether a stream's frame that may need a relocalization waits for it (as with relocalize_async
  // false) although the server relocalizes in the background: when the relocalization threads have
  // nothing to do, waiting delays no other robot, and the fix then comes on the frame that completes
  // the relocalization's scans (frame 2 of a robot that starts) instead of one or more frames later.
  bool waitForRelocalization(const std::shared_ptr<Background>& bg) const {
    if (!options.relocalize_wait_when_idle || !bg) return false;
    {
      std::lock_guard lock(bg->mu);
      if (bg->running || bg->ready) return false;  // this stream's background job comes first
    }
    return relocalizing.load() == 0;
  }

  // Tracks the frame, or answers it LOST and starts its relocalization in the background (unless one
  // runs already); a finished one is adopted first.
  void answerAsync(LocalizationSession& session, const SessionFrame& sf, const std::shared_ptr<Background>& bg,
                   v1::Estimate* out) {
    {
      std::lock_guard lock(bg->mu);
      if (bg->ready) {
        session.adopt(bg->result, bg->job);
        bg->ready = false;
      }
    }
    if (auto e = session.track(sf)) {
      toProto(*e, out);
      return;
    }
    bool start = false;
    {
      std::lock_guard lock(bg->mu);
      if (!bg->running) bg->running = start = true;
    }
    RelocalizationJob job = session.relocalizationJob(sf);
    SessionEstimate lost;
    lost.pose = job.predicted;
    toProto(lost, out);
    if (!start) return;
    // The job holds copies only: it may outlive the stream (a client that goes away).
    ++relocalizing;
    relocalize_pool.submit([this, bg, job = std::move(job), map = map, options = options.tracker] {
      std::optional<SessionEstimate> r;
      try {
        r = runRelocalization(*map, job, options);
      } catch (const std::exception&) {
      }
      --relocalizing;
      std::lock_guard lock(bg->mu);
      bg->result = std::move(r);
      bg->job = job;
      bg->ready = true;
      bg->running = false;
    });
  }

  void finishRelocalization(LocalizationSession* session, const SessionFrame& frame, v1::Estimate* out,
                            Clock::time_point received) {
    try {
      toProto(session->relocalize(frame), out);
    } catch (const std::exception& e) {
      errorAnswer(out, kInternal, std::string("internal error: ") + e.what());
    }
    record(out, received);
  }

  void record(v1::Estimate* out, Clock::time_point received) {
    const double ms = msSince(received);
    out->set_server_ms(ms);
    window.record(ms);
    ++frames;
    switch (out->kind()) {
      case v1::TRACKED: ++tracked; break;
      case v1::RELOCALIZED: ++relocalized; break;
      case v1::LOST: ++lost; break;
      default: ++errors; break;
    }
  }

  void shutdown();
  void removeStream(StreamReactor* r);
  ServerCounts counts() const;

  std::shared_ptr<const ServiceMap> map;
  ServerOptions options;
  MapName name;
  // Stream relocalizations submitted and not yet computed (both kinds): none means a frame that needs
  // one may wait for it without waiting behind another (waitForRelocalization). Declared
  // before the pools, whose tasks count it down.
  std::atomic<int> relocalizing{0};
  FramePool pool;             // tracking, and everything else
  FramePool relocalize_pool;  // relocalizations of streams
  Service service;
  std::unique_ptr<grpc::Server> server;
  int port = 0;
  std::string host;
  Clock::time_point start = Clock::now();
  LatencyWindow window;
  std::atomic<std::uint64_t> frames{0}, errors{0}, tracked{0}, relocalized{0}, lost{0};
  std::atomic<std::uint64_t> sessions_total{0};

  mutable std::mutex mu;  // guards streams
  std::map<StreamReactor*, std::shared_ptr<StreamReactor>> streams;
  std::atomic<bool> draining{false};
  std::mutex shutdown_mu;
  bool shut = false;
  std::condition_variable streams_cv;
};

// One robot's stream: read a frame, compute it on the pool, write its answer, read the next. One
// frame at a time, so answers come in order and the session needs no lock. gRPC calls may run the
// next reaction inline, so every one of them is made outside mu_; the reactor is owned by the
// server's table of streams, from which OnDone removes it.
class StreamReactor final : public grpc::ServerBidiReactor<ByteBuffer, ByteBuffer> {
 public:
  explicit StreamReactor(LocalizationServer::Impl& impl) : impl_(impl), session_(impl.map, impl.options.tracker) {}

  void start(bool refuse) {
    if (refuse) {
      finished_ = true;
      Finish(grpc::Status(grpc::StatusCode::UNAVAILABLE, "server shutting down"));
    } else {
      StartRead(&in_);
    }
  }

  void OnReadDone(bool ok) override {
    {
      std::lock_guard lock(mu_);
      if (finished_) return;
      if (ok) {
        busy_ = true;
      } else {
        finished_ = true;  // the client closed its side (all its frames are answered) or went away
      }
    }
    if (!ok) {
      Finish(grpc::Status::OK);
      return;
    }
    const auto received = Clock::now();
    impl_.pool.submit([this, received] { compute(received); });
  }

  void OnWriteDone(bool ok) override {
    bool finish = false;
    grpc::Status status;
    {
      std::lock_guard lock(mu_);
      busy_ = false;
      if (finished_) return;
      if (!ok) {
        finish = true;
        status = grpc::Status(grpc::StatusCode::CANCELLED, "client went away");
      } else if (impl_.draining) {
        finish = true;
        status = grpc::Status(grpc::StatusCode::UNAVAILABLE, "server shutting down");
      }
      finished_ = finish;
    }
    if (finish)
      Finish(status);
    else
      StartRead(&in_);
  }

  void OnDone() override { impl_.removeStream(this); }

  // Shutdown: an idle stream (waiting for its next frame) is ended now; a busy one after its answer.
  void drain() {
    {
      std::lock_guard lock(mu_);
      if (busy_ || finished_) return;
      finished_ = true;
    }
    Finish(grpc::Status(grpc::StatusCode::UNAVAILABLE, "server shutting down"));
  }

 private:
  void compute(Clock::time_point received) {
    std::string bytes;
    std::vector<grpc::Slice> slices;
    if (in_.Dump(&slices).ok())
      for (const auto& s : slices) bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
    answer_.Clear();
    std::optional<SessionFrame> later;
    impl_.answer(&bytes, nullptr, &session_, &answer_, received, &later, background_);
    if (later) {
      ++impl_.relocalizing;
      impl_.relocalize_pool.submit([this, frame = std::move(*later), received] {
        impl_.finishRelocalization(&session_, frame, &answer_, received);
        --impl_.relocalizing;  // before the answer goes out: the robot's next frame may come at once
        write();
      });
      return;
    }
    write();
  }

  void write() {
    const std::string wire = answer_.SerializeAsString();
    grpc::Slice slice(wire);
    out_ = ByteBuffer(&slice, 1);
    StartWrite(&out_);
  }

  LocalizationServer::Impl& impl_;
  LocalizationSession session_;
  ByteBuffer in_, out_;
  v1::Estimate answer_;
  std::shared_ptr<Background> background_ = std::make_shared<Background>();
  std::mutex mu_;
  bool busy_ = false, finished_ = false;
};

void LocalizationServer::Impl::removeStream(StreamReactor* r) {
  std::shared_ptr<StreamReactor> keep;  // released after the lock: it may be the last owner
  {
    std::lock_guard lock(mu);
    auto it = streams.find(r);
    if (it != streams.end()) {
      keep = std::move(it->second);
      streams.erase(it);
    }
  }
  streams_cv.notify_all();
}

ServerCounts LocalizationServer::Impl::counts() const {
  ServerCounts c;
  {
    std::lock_guard lock(mu);
    c.sessions_open = streams.size();
  }
  c.sessions_total = sessions_total;
  c.frames = frames;
  c.errors = errors;
  c.tracked = tracked;
  c.relocalized = relocalized;
  c.lost = lost;
  c.latency = window.summary();
  c.uptime_s = std::chrono::duration<double>(Clock::now() - start).count();
  return c;
}

grpc::ServerBidiReactor<ByteBuffer, ByteBuffer>* LocalizationServer::Impl::Service::Localize(
    grpc::CallbackServerContext*) {
  auto r = std::make_shared<StreamReactor>(impl_);
  bool refuse;
  {
    std::lock_guard lock(impl_.mu);
    refuse = impl_.draining;
    impl_.streams.emplace(r.get(), r);
  }
  ++impl_.sessions_total;
  r->start(refuse);
  return r.get();
}

grpc::ServerUnaryReactor* LocalizationServer::Impl::Service::Relocalize(grpc::CallbackServerContext* ctx,
                                                                       const v1::Frame* request,
                                                                       v1::Estimate* response) {
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  const auto received = Clock::now();
  impl_.relocalize_pool.submit([this, reactor, request, response, received] {
    impl_.answer(nullptr, request, nullptr, response, received);
    if (response->kind() == v1::ERROR)
      reactor->Finish(grpc::Status(static_cast<grpc::StatusCode>(response->error().code()), response->error().message()));
    else
      reactor->Finish(grpc::Status::OK);
  });
  return reactor;
}

grpc::ServerUnaryReactor* LocalizationServer::Impl::Service::GetMetrics(grpc::CallbackServerContext* ctx,
                                                                       const v1::MetricsRequest*,
                                                                       v1::Metrics* m) {
  const ServerCounts c = impl_.counts();
  m->set_sessions_open(c.sessions_open);
  m->set_sessions_total(c.sessions_total);
  m->set_frames(c.frames);
  m->set_errors(c.errors);
  m->set_tracked(c.tracked);
  m->set_relocalized(c.relocalized);
  m->set_lost(c.lost);
  m->set_fps(c.latency.fps);
  m->set_window_s(c.latency.window_s);
  m->set_p50_ms(c.latency.p50_ms);
  m->set_p90_ms(c.latency.p90_ms);
  m->set_p99_ms(c.latency.p99_ms);
  m->set_max_ms(c.latency.max_ms);
  m->set_uptime_s(c.uptime_s);
  m->set_map(impl_.map->path);
  m->set_map_segments(impl_.map->segments.size());
  m->set_map_points(impl_.map->points->size());
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  reactor->Finish(grpc::Status::OK);
  return reactor;
}

void ServerOptions::validate() const {
  if (listen.empty()) throw InvalidArgument("--listen must be HOST:PORT");
  if (threads < 0) throw InvalidArgument("--threads must be >= 0");
  if (relocalize_threads < 0) throw InvalidArgument("--relocalize-threads must be >= 0");
  if (max_frame_bytes < 64) throw InvalidArgument("max_frame_bytes must be >= 64");
  if (max_receive_bytes < max_frame_bytes) throw InvalidArgument("max_receive_bytes must be >= max_frame_bytes");
  if (max_receive_bytes > (1u << 30)) throw InvalidArgument("max_receive_bytes must be <= 1 GiB");
  if (max_rays < 2) throw InvalidArgument("max_rays must be >= 2");
  if (!(shutdown_grace_s >= 0)) throw InvalidArgument("shutdown_grace_s must be >= 0");
  tracker.validate();
  map.validate();
}

LocalizationServer::LocalizationServer(std::shared_ptr<const ServiceMap> map, ServerOptions options,
                                       std::string map_name) {
  if (!map) throw InvalidArgument("LocalizationServer: no map");
  options.validate();
  impl_ = std::make_unique<Impl>(std::move(map), std::move(options), std::move(map_name));
  grpc::EnableDefaultHealthCheckService(true);
  grpc::ServerBuilder builder;
  builder.AddListeningPort(impl_->options.listen, grpc::InsecureServerCredentials(), &impl_->port);
  builder.SetMaxReceiveMessageSize(static_cast<int>(impl_->options.max_receive_bytes));
  // Two servers on one port would split the robots between them at random.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.RegisterService(&impl_->service);
  impl_->server = builder.BuildAndStart();
  if (!impl_->server || impl_->port == 0) {
    impl_->pool.stop();
    throw IoError("cannot listen on " + impl_->options.listen + " (address in use or not local?)");
  }
  impl_->host = impl_->options.listen.substr(0, impl_->options.listen.rfind(':'));
  if (auto* health = impl_->server->GetHealthCheckService()) health->SetServingStatus(true);
}

LocalizationServer::~LocalizationServer() {
  shutdown();
  wait();
}

int LocalizationServer::port() const { return impl_->port; }
std::string LocalizationServer::address() const { return impl_->host + ":" + std::to_string(impl_->port); }

void LocalizationServer::Impl::shutdown() {
  {
    std::lock_guard lock(shutdown_mu);
    if (shut) return;
    shut = true;
  }
  if (auto* health = server->GetHealthCheckService()) health->SetServingStatus(false);
  std::vector<std::shared_ptr<StreamReactor>> open;
  {
    std::lock_guard lock(mu);
    draining = true;
    for (auto& [raw, r] : streams) open.push_back(r);
  }
  for (auto& r : open) r->drain();
  open.clear();
  {
    std::unique_lock lock(mu);
    streams_cv.wait_for(lock, std::chrono::duration<double>(options.shutdown_grace_s), [&] { return streams.empty(); });
  }
  server->Shutdown(std::chrono::system_clock::now() + std::chrono::milliseconds(100));
  pool.stop();
  relocalize_pool.stop();
}

void LocalizationServer::shutdown() { impl_->shutdown(); }

void LocalizationServer::wait() { impl_->server->Wait(); }

ServerCounts LocalizationServer::counts() const { return impl_->counts(); }

}  // namespace selfloc::service
