// Time of extractScanSegments per scan (paper section 4: every scan becomes a partial map before two
// maps can be integrated, so this runs twice per pair in the pairs-1m protocol). Scans are ray-cast here
// against a furnished room with 1 cm Gaussian range noise: 361 rays (0.5 degree, the paper's laser) and
// 180 rays (1 degree, most Radish logs); and the 910 real scans of the intel log (180 rays) in turn, when
// SELFLOC_DATASETS_DIR holds it. One thread; Google Benchmark prints the machine beside it.
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "sensors/laser/carmen_log.h"
#include "sensors/laser/segment_extraction.h"

namespace {

using selfloc::Pose2;
using selfloc::Segment;
using selfloc::Vec2;
using selfloc::laser::LaserScan;

std::vector<Segment> box(double x0, double y0, double x1, double y1) {
  return {{{x0, y0}, {x1, y0}}, {{x1, y0}, {x1, y1}}, {{x1, y1}, {x0, y1}}, {{x0, y1}, {x0, y0}}};
}

// A 10 m x 7 m room with a doorway gap, two boxes and a pillar: a dozen segments per scan.
std::vector<Segment> furnishedRoom() {
  std::vector<Segment> walls = {{{-3.0, -3.0}, {7.0, -3.0}}, {{7.0, -3.0}, {7.0, 4.0}},
                                {{7.0, 4.0}, {2.0, 4.0}},    {{1.0, 4.0}, {-3.0, 4.0}},
                                {{-3.0, 4.0}, {-3.0, -3.0}}};
  for (const auto& s : box(2.0, -1.5, 2.8, -0.7)) walls.push_back(s);
  for (const auto& s : box(4.5, 1.5, 5.5, 2.2)) walls.push_back(s);
  for (const auto& s : box(1.0, 1.0, 1.3, 1.3)) walls.push_back(s);
  return walls;
}

double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

LaserScan castScan(std::size_t rays, unsigned seed) {
  const std::vector<Segment> walls = furnishedRoom();
  const Pose2 pose(-1.0, 0.3, 0.2);
  LaserScan scan;
  scan.angle_min = -std::numbers::pi / 2;  // the CARMEN 180 degree fan (BENCHMARK.md)
  scan.angle_increment = std::numbers::pi / static_cast<double>(rays % 2 ? rays - 1 : rays);
  scan.ranges.resize(rays);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.01);
  for (std::size_t k = 0; k < rays; ++k) {
    const double a = pose.theta + scan.angle(k);
    const Vec2 u(std::cos(a), std::sin(a));
    double best = std::numeric_limits<double>::infinity();
    for (const Segment& w : walls) {
      const Vec2 e = w.b - w.a, d = w.a - pose.translation();
      const double denom = cross(u, e);
      if (std::abs(denom) < 1e-12) continue;
      const double t = cross(d, e) / denom, s = cross(d, u) / denom;
      if (t > 0 && s >= 0 && s <= 1 && t < best) best = t;
    }
    scan.ranges[k] = std::isfinite(best) ? best + noise(rng) : scan.range_max + 10.0;  // sentinel
  }
  return scan;
}

void BM_ExtractScanSegments(benchmark::State& state) {
  const auto rays = static_cast<std::size_t>(state.range(0));
  // A few noise draws so the timing is not that of one lucky scan.
  std::vector<LaserScan> scans;
  for (unsigned seed = 1; seed <= 8; ++seed) scans.push_back(castScan(rays, seed));
  const selfloc::laser::SegmentExtractionOptions options;
  std::size_t i = 0, segments = 0;
  for (auto _ : state) {
    auto out = selfloc::laser::extractScanSegments(scans[i++ % scans.size()], options);
    segments += out.size();
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.counters["segments_per_scan"] =
      static_cast<double>(segments) / static_cast<double>(state.iterations());
  state.counters["rays_per_s"] = benchmark::Counter(static_cast<double>(rays) * state.iterations(),
                                                    benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ExtractScanSegments)->Arg(361)->Arg(180)->Unit(benchmark::kNanosecond);

void BM_ExtractIntelScans(benchmark::State& state) {
  const std::string path = SELFLOC_DATASETS_DIR "/intel-corrected.log.gz";
  if (!std::filesystem::exists(path)) {
    state.SkipWithError(("dataset not found: " + path).c_str());
    return;
  }
  const auto log = selfloc::laser::readCarmenLog(path);  // parsing is not timed
  const selfloc::laser::SegmentExtractionOptions options;
  std::size_t i = 0, segments = 0;
  for (auto _ : state) {
    auto out = selfloc::laser::extractScanSegments(log.scans[i++ % log.scans.size()].scan, options);
    segments += out.size();
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.counters["segments_per_scan"] =
      static_cast<double>(segments) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_ExtractIntelScans)->Unit(benchmark::kNanosecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::AddCustomContext("threads", "1");
  benchmark::AddCustomContext("what", "ns per scan = Time column (one extractScanSegments call)");
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
