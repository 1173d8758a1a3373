// The gRPC service on a free loopback port, in-process: a simulated log streamed and every pose
// checked against the truth; bad frames answered INVALID_ARGUMENT with the stream up; raw garbage
// and oversized frames; a client that goes away mid-stream; 20 robots at once; health, metrics and
// the graceful shutdown. Every test talks to 127.0.0.1 only and is bounded in frames and time.
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <thread>

#include "robot/service/frame_convert.h"
#include "robot/service/replay_client.h"
#include "robot/service/selfloc.grpc.pb.h"
#include "service_fixture.h"

namespace selfloc {
namespace {

namespace v1 = ::selfloc::v1;
using service::LocalizationServer;

std::unique_ptr<v1::Localization::Stub> stubFor(const LocalizationServer& s) {
  return v1::Localization::NewStub(grpc::CreateChannel(s.address(), grpc::InsecureChannelCredentials()));
}

void setDeadline(grpc::ClientContext& ctx, int seconds = 60) {
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(seconds));
}

v1::Frame officeFrame(std::size_t k) { return service::toProto(testing::officeLog().scans[k], k); }

TEST(ServiceServer, StreamsTheOfficeLogAndEveryPoseIsNearTheTruth) {
  LocalizationServer server(testing::officeMap(), testing::loopbackOptions(), "office");
  auto stub = stubFor(server);
  grpc::ClientContext ctx;
  setDeadline(ctx);
  auto stream = stub->Localize(&ctx);
  const auto& log = testing::officeLog();
  const std::size_t n = 60;
  for (std::size_t k = 0; k < n; ++k) {
    ASSERT_TRUE(stream->Write(officeFrame(k)));
    v1::Estimate e;
    ASSERT_TRUE(stream->Read(&e)) << "frame " << k;
    EXPECT_EQ(e.sequence(), k);
    EXPECT_DOUBLE_EQ(e.stamp(), log.scans[k].stamp);
    if (k < 2) {  // the first relocalization takes three frames (TrackerOptions::relocalize_min_scans)
      EXPECT_EQ(e.kind(), v1::LOST);
      EXPECT_FALSE(e.has_pose());
      continue;
    }
    ASSERT_TRUE(e.kind() == v1::TRACKED || e.kind() == v1::RELOCALIZED) << k << ": " << e.DebugString();
    if (k == 2) {
      EXPECT_EQ(e.kind(), v1::RELOCALIZED);
    }
    ASSERT_TRUE(e.has_pose());
    EXPECT_LT(std::hypot(e.pose().x() - log.scans[k].pose.x, e.pose().y() - log.scans[k].pose.y), 0.1) << k;
    EXPECT_LT(std::abs(wrapAngle(e.pose().theta() - log.scans[k].pose.theta)), degToRad(2)) << k;
    EXPECT_EQ(e.covariance_size(), 9);
    EXPECT_GT(e.inlier_fraction(), 0.5);
    EXPECT_GE(e.server_ms(), 0.0);
  }
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
  const auto c = server.counts();
  EXPECT_EQ(c.frames, n);
  EXPECT_EQ(c.errors, 0u);
}

TEST(ServiceServer, BadFramesAreAnsweredInvalidArgumentAndTheStreamStaysUp) {
  auto options = testing::loopbackOptions();
  options.max_rays = 1000;
  LocalizationServer server(testing::officeMap(), options, "office");
  auto stub = stubFor(server);
  grpc::ClientContext ctx;
  setDeadline(ctx);
  auto stream = stub->Localize(&ctx);
  std::vector<std::pair<v1::Frame, std::string>> cases;
  auto f = officeFrame(0);
  f.mutable_scan()->set_ranges(5, std::numeric_limits<float>::quiet_NaN());
  cases.emplace_back(f, "range 5");
  f = officeFrame(0);
  f.mutable_scan()->set_ray_count(180);
  cases.emplace_back(f, "wrong ray count");
  f = officeFrame(0);
  f.set_map("aces");
  cases.emplace_back(f, "unknown map 'aces'");
  f = officeFrame(0);
  f.clear_scan();
  cases.emplace_back(f, "no observation");
  f = officeFrame(0);
  f.mutable_omni()->add_azimuths(0.5);
  cases.emplace_back(f, "omni");
  f = officeFrame(0);
  for (int k = 0; k < 1000; ++k) f.mutable_scan()->add_ranges(1.0f);
  f.mutable_scan()->set_ray_count(0);
  cases.emplace_back(f, "more than the server's limit");
  std::uint64_t seq = 100;
  for (auto& [frame, what] : cases) {
    frame.set_sequence(seq++);
    ASSERT_TRUE(stream->Write(frame));
    v1::Estimate e;
    ASSERT_TRUE(stream->Read(&e)) << what;
    EXPECT_EQ(e.kind(), v1::ERROR) << what;
    EXPECT_EQ(e.error().code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT)) << what;
    EXPECT_NE(e.error().message().find(what), std::string::npos) << e.error().message();
    EXPECT_EQ(e.sequence(), frame.sequence());
  }
  // The stream still localizes, and the map's name is accepted.
  v1::Estimate e;
  for (std::size_t k = 0; k < 3; ++k) {
    auto good = officeFrame(k);
    good.set_map("office");
    ASSERT_TRUE(stream->Write(good));
    ASSERT_TRUE(stream->Read(&e));
  }
  EXPECT_EQ(e.kind(), v1::RELOCALIZED);
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
  EXPECT_EQ(server.counts().errors, cases.size());
}

// Raw bytes on the Localize method (what a broken client could send), through the generic stub.
class RawStream {
 public:
  explicit RawStream(const std::string& address)
      : stub_(grpc::CreateChannel(address, grpc::InsecureChannelCredentials())) {
    setDeadline(ctx_, 30);
    call_ = stub_.PrepareCall(&ctx_, "/selfloc.v1.Localization/Localize", &cq_);
    call_->StartCall(tag(1));
    EXPECT_TRUE(next(1));
  }
  ~RawStream() {
    ctx_.TryCancel();
    call_->Finish(&status_, tag(9));
    next(9);
    cq_.Shutdown();
    void* t;
    bool ok;
    while (cq_.Next(&t, &ok)) {
    }
  }
  bool write(const std::string& bytes) {
    grpc::Slice slice(bytes);
    grpc::ByteBuffer bb(&slice, 1);
    call_->Write(bb, tag(2));
    return next(2);
  }
  std::optional<v1::Estimate> read() {
    grpc::ByteBuffer bb;
    call_->Read(&bb, tag(3));
    if (!next(3)) return std::nullopt;
    std::vector<grpc::Slice> slices;
    std::string s;
    bb.Dump(&slices).ok();
    for (auto& sl : slices) s.append(reinterpret_cast<const char*>(sl.begin()), sl.size());
    v1::Estimate e;
    if (!e.ParseFromString(s)) return std::nullopt;
    return e;
  }

 private:
  static void* tag(std::intptr_t i) { return reinterpret_cast<void*>(i); }
  bool next(std::intptr_t want) {
    void* t = nullptr;
    bool ok = false;
    if (!cq_.Next(&t, &ok)) return false;
    EXPECT_EQ(t, tag(want));
    return ok;
  }
  grpc::GenericStub stub_;
  grpc::ClientContext ctx_;
  grpc::CompletionQueue cq_;
  std::unique_ptr<grpc::GenericClientAsyncReaderWriter> call_;
  grpc::Status status_;
};

TEST(ServiceServer, MalformedAndOversizedBytesAreAnsweredOnTheSameStream) {
  auto options = testing::loopbackOptions();
  options.max_frame_bytes = 4096;  // an office frame is about 1.5 kB
  options.max_receive_bytes = 1 << 20;
  LocalizationServer server(testing::officeMap(), options, "office");
  RawStream raw(server.address());
  ASSERT_TRUE(raw.write("\xff\xff\xff\xff garbage, not a protobuf"));
  auto e = raw.read();
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind(), v1::ERROR);
  EXPECT_EQ(e->error().code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_NE(e->error().message().find("malformed"), std::string::npos) << e->error().message();

  auto big = officeFrame(0);
  for (int k = 0; k < 2000; ++k) big.mutable_scan()->add_ranges(1.0f);
  ASSERT_TRUE(raw.write(big.SerializeAsString()));
  e = raw.read();
  ASSERT_TRUE(e);
  EXPECT_EQ(e->error().code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_NE(e->error().message().find("exceeds the server's limit of 4096"), std::string::npos) << e->error().message();

  ASSERT_TRUE(raw.write(officeFrame(0).SerializeAsString()));
  e = raw.read();
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind(), v1::LOST);  // a good frame, the first of the relocalization's three
  EXPECT_EQ(e->sequence(), 0u);
}

TEST(ServiceServer, TwentyRobotsAndOneThatDiesMidStreamNothingIsLost) {
  LocalizationServer server(testing::officeMap(), testing::loopbackOptions(), "office");
  // A client that goes away after 5 frames, without closing its side: its session is freed and the
  // others never notice.
  std::thread quitter([&] {
    auto stub = stubFor(server);
    grpc::ClientContext ctx;
    setDeadline(ctx);
    auto stream = stub->Localize(&ctx);
    for (std::size_t k = 0; k < 5; ++k) {
      stream->Write(officeFrame(k));
      v1::Estimate e;
      stream->Read(&e);
    }
    stream->Write(officeFrame(5));  // in flight when the client dies
    ctx.TryCancel();
    stream->Finish();
  });
  service::ReplayOptions o;
  o.target = server.address();
  o.robots = 20;
  o.frames = 15;
  o.hz = 20;
  const service::ReplayReport r = service::replayLog(testing::officeLog(), o);
  quitter.join();
  EXPECT_EQ(r.frames_sent, 20u * 15u);
  EXPECT_EQ(r.frames_answered, r.frames_sent);
  EXPECT_EQ(r.dropped, 0u);
  EXPECT_EQ(r.errors, 0u);
  EXPECT_TRUE(r.stream_errors.empty()) << r.stream_errors.front();
  EXPECT_EQ(r.lost, 2u * 20u);  // the first two frames of each robot (relocalize_min_scans)
  EXPECT_LT(r.median_trans_err_m, 0.05);
  EXPECT_EQ(r.first_fix_frame, 2);
  // Every session is gone once its client is.
  for (int i = 0; i < 100 && server.counts().sessions_open > 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(server.counts().sessions_open, 0u);
  EXPECT_EQ(server.counts().sessions_total, 21u);
}

TEST(ServiceServer, RelocalizeMetricsAndHealth) {
  LocalizationServer server(testing::officeMap(), testing::loopbackOptions(), "office");
  EXPECT_TRUE(service::waitForServing(server.address(), 5));
  auto stub = stubFor(server);
  {
    grpc::ClientContext ctx;
    setDeadline(ctx);
    v1::Estimate e;
    ASSERT_TRUE(stub->Relocalize(&ctx, officeFrame(40), &e).ok());
    EXPECT_EQ(e.kind(), v1::RELOCALIZED);
    const auto& truth = testing::officeLog().scans[40].pose;
    EXPECT_LT(std::hypot(e.pose().x() - truth.x, e.pose().y() - truth.y), 0.1);
  }
  {
    grpc::ClientContext ctx;
    setDeadline(ctx);
    auto f = officeFrame(40);
    f.mutable_scan()->set_ranges(0, -3.0f);
    v1::Estimate e;
    const grpc::Status st = stub->Relocalize(&ctx, f, &e);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(st.error_message().find("range 0"), std::string::npos) << st.error_message();
  }
  grpc::ClientContext ctx;
  setDeadline(ctx);
  v1::Metrics m;
  ASSERT_TRUE(stub->GetMetrics(&ctx, v1::MetricsRequest(), &m).ok());
  EXPECT_EQ(m.frames(), 2u);
  EXPECT_EQ(m.errors(), 1u);
  EXPECT_EQ(m.relocalized(), 1u);
  EXPECT_GT(m.p50_ms(), 0.0);
  EXPECT_GE(m.p99_ms(), m.p50_ms());
  EXPECT_EQ(m.map_segments(), testing::officeMap()->segments.size());
}

TEST(ServiceServer, ShutdownAnswersTheFrameInFlightThenEndsTheStream) {
  auto server = std::make_unique<LocalizationServer>(testing::officeMap(), testing::loopbackOptions(), "office");
  const std::string address = server->address();
  auto stub = stubFor(*server);
  grpc::ClientContext ctx;
  setDeadline(ctx);
  auto stream = stub->Localize(&ctx);
  v1::Estimate e;
  for (std::size_t k = 0; k < 2; ++k) {
    ASSERT_TRUE(stream->Write(officeFrame(k)));
    ASSERT_TRUE(stream->Read(&e));
  }
  ASSERT_TRUE(stream->Write(officeFrame(2)));  // a relocalization: the slow kind
  std::thread stopper([&] { server->shutdown(); });
  // Either the frame reached the server before the shutdown (then it is answered) or the stream is
  // refused; never a frame taken and dropped.
  const bool answered = stream->Read(&e);
  if (answered) {
    EXPECT_EQ(e.kind(), v1::RELOCALIZED);
  }
  EXPECT_FALSE(stream->Read(&e));
  const grpc::Status st = stream->Finish();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAVAILABLE) << st.error_message();
  stopper.join();
  const auto c = server->counts();
  EXPECT_EQ(c.frames, answered ? 3u : 2u);
  server.reset();
  EXPECT_FALSE(service::waitForServing(address, 0.3));
}

TEST(ServiceServer, AnAddressInUseIsAnIoError) {
  LocalizationServer a(testing::officeMap(), testing::loopbackOptions(), "office");
  auto o = testing::loopbackOptions();
  o.listen = a.address();
  EXPECT_THROW(LocalizationServer(testing::officeMap(), o, "office"), IoError);
}

}  // namespace
}  // namespace selfloc

namespace selfloc {
namespace {

TEST(ServiceServer, BackgroundRelocalizationAnswersAtOnceThenSaysRelocalized) {
  auto options = testing::loopbackOptions();
  options.relocalize_async = true;
  options.relocalize_wait_when_idle = false;
  LocalizationServer server(testing::officeMap(), options, "office");
  auto stub = stubFor(server);
  grpc::ClientContext ctx;
  setDeadline(ctx);
  auto stream = stub->Localize(&ctx);
  const auto& log = testing::officeLog();
  std::size_t lost = 0, relocalized = 0, tracked = 0;
  for (std::size_t k = 0; k < 40; ++k) {
    ASSERT_TRUE(stream->Write(officeFrame(k)));
    v1::Estimate e;
    ASSERT_TRUE(stream->Read(&e));
    ASSERT_EQ(e.sequence(), k);
    if (e.kind() == v1::LOST) {
      ASSERT_EQ(relocalized, 0u) << "lost after the fix at frame " << k;
      ++lost;
      // Let the background relocalization finish (immediate before three frames, ~0.1 s then).
      std::this_thread::sleep_for(std::chrono::milliseconds(k == 2 ? 500 : 100));
      continue;
    }
    ASSERT_TRUE(e.has_pose());
    EXPECT_LT(std::hypot(e.pose().x() - log.scans[k].pose.x, e.pose().y() - log.scans[k].pose.y), 0.1) << k;
    if (e.kind() == v1::RELOCALIZED) {
      ++relocalized;
      EXPECT_EQ(tracked, 0u);
    } else {
      ASSERT_EQ(e.kind(), v1::TRACKED);
      ++tracked;
    }
  }
  EXPECT_EQ(lost, 3u);  // frames 0 and 1 (too few), 2 (started the relocalization)
  EXPECT_EQ(relocalized, 1u);
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
}


// The default: background relocalization, but a robot alone on the server (the relocalization threads
// idle) waits for its fix, which then comes on the frame that completes the relocalization's scans.
TEST(ServiceServer, AnIdleServerRelocalizesOnTheThirdFrame) {
  auto options = testing::loopbackOptions();
  options.relocalize_async = true;
  options.relocalize_wait_when_idle = true;
  LocalizationServer server(testing::officeMap(), options, "office");
  auto stub = stubFor(server);
  grpc::ClientContext ctx;
  setDeadline(ctx);
  auto stream = stub->Localize(&ctx);
  const auto& log = testing::officeLog();
  const std::size_t min_scans = options.tracker.relocalize_min_scans;
  for (std::size_t k = 0; k < 20; ++k) {
    ASSERT_TRUE(stream->Write(officeFrame(k)));
    v1::Estimate e;
    ASSERT_TRUE(stream->Read(&e));
    ASSERT_EQ(e.sequence(), k);
    if (k + 1 < min_scans) {
      EXPECT_EQ(e.kind(), v1::LOST) << k;
      continue;
    }
    EXPECT_EQ(e.kind(), k + 1 == min_scans ? v1::RELOCALIZED : v1::TRACKED) << k;
    ASSERT_TRUE(e.has_pose()) << k;
    EXPECT_LT(std::hypot(e.pose().x() - log.scans[k].pose.x, e.pose().y() - log.scans[k].pose.y), 0.1) << k;
  }
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
}


// A robot's process killed with SIGKILL mid-stream (no cancel, no close: the kernel drops its
// connection): the server frees its session and keeps answering the robots that stream after it.
TEST(ServiceServer, AClientProcessKilledMidStreamDoesNotDisturbTheOthers) {
  const std::string binary = std::string(SELFLOC_BIN_DIR) + "/selfloc";
  if (!std::filesystem::exists(binary)) GTEST_SKIP() << binary << " not built";
  LocalizationServer server(testing::officeMap(), testing::loopbackOptions(), "office");
  const std::string log = std::string(SELFLOC_DATA_DIR) + "/office.log";
  const std::string to = server.address();
  std::vector<std::string> args = {binary, "replay", log, "--to", to, "--hz", "20", "--robots", "2"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, binary.c_str(), nullptr, nullptr, argv.data(), environ), 0);
  // Killed once both of its robots are streaming.
  for (int i = 0; i < 500 && server.counts().frames < 10; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const service::ServerCounts before = server.counts();
  EXPECT_GE(before.frames, 10u);
  EXPECT_EQ(before.sessions_open, 2u);
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFSIGNALED(status));

  service::ReplayOptions o;
  o.target = to;
  o.robots = 5;
  o.frames = 12;
  o.hz = 20;
  const service::ReplayReport r = service::replayLog(testing::officeLog(), o);
  EXPECT_EQ(r.frames_sent, 5u * 12u);
  EXPECT_EQ(r.frames_answered, r.frames_sent);
  EXPECT_EQ(r.dropped, 0u);
  EXPECT_EQ(r.errors, 0u);
  EXPECT_TRUE(r.stream_errors.empty()) << r.stream_errors.front();
  EXPECT_LT(r.median_trans_err_m, 0.05);
  for (int i = 0; i < 250 && server.counts().sessions_open > 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(server.counts().sessions_open, 0u);
  EXPECT_EQ(server.counts().sessions_total, 7u);
}

}  // namespace
}  // namespace selfloc
