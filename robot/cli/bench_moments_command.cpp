#include "robot/cli/bench_moments_command.h"

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "engine/error.h"
#include "engine/vision/moment_image.h"
#include "robot/io/atomic_file.h"
#include "sensors/floorcam/opencv_moments.h"

namespace selfloc::cli {

namespace {

// Wall times (ms) of `reps` runs after one warm-up run. On a shared machine a run can lose the CPU for
// milliseconds, so the headline is the fastest run (the computation's own cost); the median is kept too.
struct Timing {
  double min_ms = 0, median_ms = 0;
};
std::vector<Timing>* g_timings = nullptr;
double medianMs(int reps, const std::function<void()>& f) {
  f();
  std::vector<double> t;
  for (int i = 0; i < reps; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    t.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(t.begin(), t.end());
  if (g_timings) g_timings->push_back({t.front(), t[t.size() / 2]});
  return t.front();
}

// A floor-like frame: smooth blotches, fine grain and a few uniform rectangles (content does not change
// the kernels' work, but keeps the numbers realistic).
cv::Mat benchFrame(int w, int h) {
  cv::Mat coarse(h / 16, w / 16, CV_32FC3), field;
  cv::randu(coarse, 60.0, 190.0);
  cv::resize(coarse, field, {w, h}, 0, 0, cv::INTER_CUBIC);
  cv::Mat grain(h, w, CV_32FC3);
  cv::randn(grain, 0.0, 12.0);
  cv::Mat frame;
  cv::Mat(field + grain).convertTo(frame, CV_8UC3);
  cv::rectangle(frame, {100, 80, 150, 120}, cv::Scalar(40, 60, 160), cv::FILLED);
  cv::rectangle(frame, {500, 200, 120, 200}, cv::Scalar(150, 150, 150), cv::FILLED);
  return frame;
}

}  // namespace

int runBenchMoments(int argc, char** argv) {
  CLI::App app{
      "Times the moment image (eq. 9: per pixel and RGB channel the mean and 4th central moment over a\n"
      "window) on one 768 x 576 RGB frame, in one run: the same computation composed of OpenCV calls\n"
      "(convertTo, multiply, boxFilter per power, combined), the dense kernel and the sparse kernel, at\n"
      "--threads and at 1 thread, and the memory-bandwidth limit: one streaming pass that reads the frame\n"
      "and writes the two float outputs (limit_ms). Times: the fastest of --reps runs after a warm-up\n"
      "(a shared machine steals whole milliseconds from single runs); *_median_ms: the medians.\n"
      "Prints the JSON; --json also writes it to FILE.",
      "bench moments"};
  int threads = 1, window = 7, step = 4, reps = 15, width = 768, height = 576;
  std::string json_path;
  app.add_option("--threads", threads, "threads of the kernels and of OpenCV (>= 1)")->capture_default_str();
  app.add_option("--window", window, "window side (odd, 1..15)")->capture_default_str();
  app.add_option("--grid-step", step, "sparse kernel grid spacing")->capture_default_str();
  app.add_option("--reps", reps, "timed runs per measurement")->capture_default_str();
  app.add_option("--width", width, "frame width")->capture_default_str();
  app.add_option("--height", height, "frame height")->capture_default_str();
  app.add_option("--json", json_path, "also write the result here");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (threads < 1) throw InvalidArgument("bench moments: --threads must be >= 1");
  if (reps < 1) throw InvalidArgument("bench moments: --reps must be >= 1");
  if (width < 16 || height < 16) throw InvalidArgument("bench moments: the frame must be at least 16 x 16");

  const cv::Mat frame = benchFrame(width, height);
  const ImageView8 view{frame.data, frame.cols, frame.rows, 3, static_cast<std::ptrdiff_t>(frame.step[0])};
  const int old_cv_threads = cv::getNumThreads();
  std::vector<Timing> timings;  // in the order measured: limit, opencv, dense, sparse (then at 1 thread)
  g_timings = &timings;

  // The memory-bandwidth limit: read the frame once and write both float planes once.
  const std::size_t values = static_cast<std::size_t>(width) * height * 3;
  std::vector<std::uint8_t> copy(values);
  std::vector<float> out_a(values), out_b(values);
  const double limit_ms = medianMs(reps, [&] {
    std::memcpy(copy.data(), frame.data, values);
    std::fill(out_a.begin(), out_a.end(), static_cast<float>(copy[values / 2]));
    std::fill(out_b.begin(), out_b.end(), static_cast<float>(copy[values / 3]));
  });

  auto measure = [&](int t, double& cv_ms, double& dense_ms, double& sparse_ms, MomentImage& dense,
                     MomentImage& sparse, floorcam::OpenCvMoments& cvm) {
    cv::setNumThreads(t);
    floorcam::OpenCvMomentsWork work;
    cv_ms = medianMs(reps, [&] { floorcam::momentsOpenCv(frame, window, cvm, work); });
    MomentKernel kernel({window, step, t});
    dense_ms = medianMs(reps, [&] { kernel.dense(view, dense); });
    sparse_ms = medianMs(reps, [&] { kernel.sparse(view, sparse); });
  };
  double cv_ms = 0, dense_ms = 0, sparse_ms = 0, cv1 = 0, dense1 = 0, sparse1 = 0;
  MomentImage dense, sparse, dense_1, sparse_1;
  floorcam::OpenCvMoments cvm, cvm1;
  measure(threads, cv_ms, dense_ms, sparse_ms, dense, sparse, cvm);
  if (threads > 1) measure(1, cv1, dense1, sparse1, dense_1, sparse_1, cvm1);
  cv::setNumThreads(old_cv_threads);

  // Agreement, so the timed computations are the same computation.
  double max_mean_diff = 0, max_m4_rel_diff = 0;
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u)
      for (int c = 0; c < 3; ++c) {
        const std::size_t i = dense.index(u, v, c);
        max_mean_diff = std::max(max_mean_diff, std::abs(double(cvm.mean.at<cv::Vec3f>(v, u)[c]) - dense.mean[i]));
        max_m4_rel_diff = std::max(max_m4_rel_diff, std::abs(double(cvm.moment4.at<cv::Vec3f>(v, u)[c]) - dense.moment4[i]) /
                                                        (1e3 + dense.moment4[i]));
      }
  bool identical_threads = true;
  if (threads > 1) identical_threads = dense.mean == dense_1.mean && dense.moment4 == dense_1.moment4 &&
                                       sparse.mean == sparse_1.mean && sparse.moment4 == sparse_1.moment4;

  nlohmann::json j = {{"threads", threads},
                      {"hardware_threads", std::thread::hardware_concurrency()},
                      {"width", width},
                      {"height", height},
                      {"window", window},
                      {"grid_step", step},
                      {"reps", reps},
                      {"opencv_version", CV_VERSION},
                      {"opencv_ms", cv_ms},
                      {"dense_ms", dense_ms},
                      {"sparse_ms", sparse_ms},
                      {"limit_ms", limit_ms},
                      {"dense_speedup_vs_opencv", cv_ms / dense_ms},
                      {"sparse_speedup_vs_opencv", cv_ms / sparse_ms},
                      {"sparse_speedup_vs_dense", dense_ms / sparse_ms},
                      {"dense_vs_limit", dense_ms / limit_ms},
                      {"opencv_max_mean_diff", max_mean_diff},
                      {"opencv_max_m4_rel_diff", max_m4_rel_diff}};
  if (threads > 1) {
    j["opencv_ms_1thread"] = cv1;
    j["dense_ms_1thread"] = dense1;
    j["sparse_ms_1thread"] = sparse1;
    j["dense_speedup_vs_1thread"] = dense1 / dense_ms;
    j["sparse_speedup_vs_1thread"] = sparse1 / sparse_ms;
    j["identical_across_threads"] = identical_threads;
  }
  j["timing"] = "fastest of reps runs after a warm-up; *_median_ms: the median";
  const char* names[] = {"limit", "opencv", "dense", "sparse", "opencv_1thread", "dense_1thread", "sparse_1thread"};
  for (std::size_t i = 0; i < timings.size() && i < 7; ++i) j[std::string(names[i]) + "_median_ms"] = timings[i].median_ms;
  g_timings = nullptr;
  const std::string text = j.dump(2) + "\n";
  std::fputs(text.c_str(), stdout);
  if (!json_path.empty()) writeFileAtomically(json_path, text);
  return identical_threads ? 0 : 1;
}

}  // namespace selfloc::cli
