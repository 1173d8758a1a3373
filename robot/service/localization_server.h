#pragma once
// The live localization service (issue 17): a gRPC server of robot/service/selfloc.proto over one
// read-only map. Each Localize stream is a robot with its own LocalizationSession; its frames are
// computed one at a time, in order, on the server's task_arena, and every accepted frame gets exactly
// one answer (a bad one an ERROR answer with code INVALID_ARGUMENT: the stream stays up). Relocalize
// is one frame with no track; GetMetrics the counts and latency percentiles. The standard
// grpc.health.v1 service answers SERVING while the server accepts streams.
#include <cstdint>
#include <memory>
#include <string>

#include "robot/service/latency_stats.h"
#include "robot/service/service_map.h"
#include "robot/service/service_options.h"

namespace selfloc::service {

struct ServerCounts {
  std::uint64_t sessions_open = 0, sessions_total = 0;
  std::uint64_t frames = 0, errors = 0, tracked = 0, relocalized = 0, lost = 0;
  LatencySummary latency;
  double uptime_s = 0;
};

class LocalizationServer {
 public:
  // Starts serving `map` on options.listen ("HOST:PORT"; port 0 picks a free one). Throws
  // InvalidArgument for bad options, IoError when the address cannot be bound.
  LocalizationServer(std::shared_ptr<const ServiceMap> map, ServerOptions options, std::string map_name);
  ~LocalizationServer();  // shutdown() then wait()
  LocalizationServer(const LocalizationServer&) = delete;
  LocalizationServer& operator=(const LocalizationServer&) = delete;

  int port() const;                 // the bound port
  std::string address() const;      // HOST:PORT actually bound
  // Graceful: health turns NOT_SERVING, no new stream is accepted, frames being computed are
  // answered, idle streams end with UNAVAILABLE, and after shutdown_grace_s the rest is cancelled.
  // Idempotent, callable from any thread (not from a signal handler).
  void shutdown();
  void wait();                      // until shut down
  ServerCounts counts() const;

  struct Impl;  // the gRPC side, opaque (localization_server.cpp)

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace selfloc::service
