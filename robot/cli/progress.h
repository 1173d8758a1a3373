#pragma once
// A progress bar on stderr for long runs (done / total, rate, time left), silent when stderr is not
// a terminal, so logs and CI output stay clean.
#include <chrono>
#include <cstddef>
#include <string>

namespace selfloc {

class ProgressBar {
 public:
  ProgressBar(std::string what, std::size_t total);
  ~ProgressBar();
  void update(std::size_t done);
  void finish();

 private:
  std::string what_;
  std::size_t total_;
  bool enabled_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace selfloc
