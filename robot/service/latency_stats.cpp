#include "robot/service/latency_stats.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace selfloc::service {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double h = std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

LatencyWindow::LatencyWindow(std::size_t capacity, double fps_window_s)
    : capacity_(std::max<std::size_t>(capacity, 1)), fps_window_s_(fps_window_s) {}

void LatencyWindow::record(double ms) {
  const auto now = Clock::now();
  std::lock_guard lock(mu_);
  if (ms_.size() < capacity_) {
    ms_.push_back(ms);
    at_.push_back(now);
  } else {
    ms_[next_] = ms;
    at_[next_] = now;
    next_ = (next_ + 1) % capacity_;
  }
}

LatencySummary LatencyWindow::summary() const {
  std::vector<double> ms;
  std::size_t recent = 0;
  const auto now = Clock::now();
  const double window = std::min(fps_window_s_, std::chrono::duration<double>(now - start_).count());
  {
    std::lock_guard lock(mu_);
    ms = ms_;
    for (const auto& t : at_) recent += std::chrono::duration<double>(now - t).count() <= fps_window_s_;
  }
  LatencySummary s;
  s.count = ms.size();
  s.window_s = window;
  s.fps = window > 0 ? static_cast<double>(recent) / window : 0.0;
  if (!ms.empty()) {
    s.p50_ms = percentile(ms, 0.5);
    s.p90_ms = percentile(ms, 0.9);
    s.p99_ms = percentile(ms, 0.99);
    s.max_ms = *std::max_element(ms.begin(), ms.end());
  }
  return s;
}

}  // namespace selfloc::service
