#pragma once
// Latency figures of the service and its clients: percentiles of a sample, and a bounded window of
// the latest per-frame times for the server's Metrics call.
#include <chrono>
#include <cstddef>
#include <mutex>
#include <vector>

namespace selfloc::service {

// The q-quantile (q in [0, 1]) of `values` by linear interpolation between the order statistics
// (type 7 of Hyndman and Fan, numpy's default). NaN for an empty sample.
double percentile(std::vector<double> values, double q);

struct LatencySummary {
  std::size_t count = 0;  // frames in the window
  double p50_ms = 0, p90_ms = 0, p99_ms = 0, max_ms = 0;
  double fps = 0;         // frames per second over the last window_s seconds
  double window_s = 0;
};

// Thread-safe: the latest `capacity` per-frame times, with when they were recorded.
class LatencyWindow {
 public:
  explicit LatencyWindow(std::size_t capacity = 10000, double fps_window_s = 10.0);
  void record(double ms);
  LatencySummary summary() const;

 private:
  using Clock = std::chrono::steady_clock;
  mutable std::mutex mu_;
  std::size_t capacity_, next_ = 0;
  double fps_window_s_;
  std::vector<double> ms_;
  std::vector<Clock::time_point> at_;
  Clock::time_point start_ = Clock::now();
};

}  // namespace selfloc::service
