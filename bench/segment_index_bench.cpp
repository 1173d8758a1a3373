// The spatial index of the transformation measure, measured: the engine's uniform grid (SegmentIndex)
// against a FLANN kd-tree and against no index at all (measureTransformBruteForce). The foundation
// issue asks for "a spatial index (FLANN, or a grid if measured faster)"; this is the measurement.
//
// Workload: the same as evaluation_bench (protocol P4). The CARMEN log named by SELFLOC_LOG (default
// ../shared/datasets/intel-corrected.log.gz beside the repository), its P1 pairs (pairsOf(log, 1 m, 50)),
// both partial maps of each pair (extractPartialMap), and the candidates of MatcherOptions{} with method
// "all": allCorners of each map, merged, capped at max_corners by strongestCorners, paired by
// pairCorners(amplitude_tolerance). Every candidate is scored with the default MatchTestOptions (what
// Matcher::evaluate ranks with). Pairs where either map has no segment are left out (match() returns
// before building anything for them). Parsing and this preparation are not timed.
//
// Three ways to compute the same measure of every candidate, all on this one thread:
//   grid   SegmentIndex(m1, max_distance) + measureTransform per candidate, max_distance =
//          max(test.max_distance, refine.test.max_distance) as in Matcher::match;
//   flann  a FLANN kd-tree (KDTreeSingleIndex, L2_Simple<float>) over points sampled along M1's
//          segments (every kSpacing metres at most, endpoints included, each tagged with its segment).
//          A moved M2 segment is sampled the same way and each sample radius-searched; the hits' segments
//          (deduplicated with a stamp array) get exactly measureTransform's tests and accumulation.
//          Radius = max_distance + kSpacing (+1 mm for float rounding): a point of the M2 segment within
//          max_distance of an M1 segment has an M2 sample within kSpacing/2 of it, and the distance to a
//          segment is 1-Lipschitz, so that sample is within max_distance + kSpacing/2 of the M1 segment,
//          whose nearest M1 sample is at most kSpacing/2 further. The candidate set is thus a superset
//          of the segments that can pass the tests, and the measure must equal the grid's exactly.
//          (The narrower radius max_distance + kSpacing/2 gives no such guarantee; the summary counts
//          how many measures it gets wrong, untimed.)
//   brute  measureTransformBruteForce: every M1 segment against every moved M2 segment.
// Building the index is part of the cost of a pair: one benchmark iteration = every pair once, each
// pair = build its index (grid, flann) + evaluate all its candidates. BM_Build/* times the builds alone.
// After the benchmarks the summary (stdout) gives ns per candidate evaluation and per pair for each way,
// the time ratios, the M1 segments tested per moved M2 segment, and whether all three give the same
// measure on every candidate (compared exactly, ==); the exit status is 1 when any differs.
#include <benchmark/benchmark.h>

#include <flann/flann.hpp>  // Index, KDTreeSingleIndex, L2_Simple, Matrix, SearchParams
#include <flann/config.h>
#include <flann/util/result_set.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "engine/candidates.h"
#include "engine/corner.h"
#include "engine/evaluation.h"
#include "engine/matcher.h"
#include "robot/pairs_protocol.h"
#include "sensors/laser/carmen_log.h"
#include "sensors/laser/segment_extraction.h"

namespace {

using selfloc::Candidate;
using selfloc::EvaluationScratch;
using selfloc::MatcherOptions;
using selfloc::MatchTestOptions;
using selfloc::PartialMap;
using selfloc::Segment;
using selfloc::SegmentIndex;
using selfloc::Vec2;

constexpr double kSpacing = 0.25;   // metres between samples along a segment (at most)
constexpr int kLeafMaxSize = 10;    // FLANN's default for KDTreeSingleIndex
constexpr double kFloatSlack = 1e-3;  // metres added to the radius for float coordinates

// ---- the FLANN index ----

using FlannDistance = flann::L2_Simple<float>;  // squared Euclidean, no unrolling (2-D points)
using FlannTree = flann::KDTreeSingleIndex<FlannDistance>;

// Caller-owned buffers kept across builds (the grid keeps nothing across builds, so only the sample
// arrays are reused here; the tree itself is built anew per pair).
struct FlannBuffers {
  std::vector<float> xy;             // samples, row-major (x, y)
  std::vector<std::uint32_t> owner;  // sample -> M1 segment
};

// Calls f(segment) for the first hit of each M1 segment: FLANN's radius search feeds addPoint.
template <class F>
class StampResultSet final : public flann::ResultSet<float> {
 public:
  StampResultSet(float radius2, const std::vector<std::uint32_t>& owner, std::vector<std::uint32_t>& stamp,
                 std::uint32_t epoch, F& f)
      : radius2_(radius2), owner_(owner), stamp_(stamp), epoch_(epoch), f_(f) {}
  bool full() const override { return true; }
  float worstDist() const override { return radius2_; }
  void addPoint(float dist, size_t index) override {
    if (!(dist < radius2_)) return;
    const std::uint32_t s = owner_[index];
    if (stamp_[s] == epoch_) return;
    stamp_[s] = epoch_;
    f_(s);
  }

 private:
  float radius2_;
  const std::vector<std::uint32_t>& owner_;
  std::vector<std::uint32_t>& stamp_;
  std::uint32_t epoch_;
  F& f_;
};

class FlannSegmentIndex {
 public:
  FlannSegmentIndex(const std::vector<Segment>& m1, double max_distance, double spacing, double radius,
                    FlannBuffers& buffers)
      : m1_(&m1), spacing_(spacing), radius2_(static_cast<float>(radius * radius)), buffers_(&buffers) {
    buffers.xy.clear();
    buffers.owner.clear();
    (void)max_distance;  // the radius carries it
    for (std::uint32_t i = 0; i < m1.size(); ++i) {
      const Segment& s = m1[i];
      const Vec2 d = s.b - s.a;
      const int steps = 1 + static_cast<int>(d.norm() / spacing);
      for (int k = 0; k <= steps; ++k) {
        const Vec2 p = s.a + d * (static_cast<double>(k) / steps);
        buffers.xy.push_back(static_cast<float>(p.x()));
        buffers.xy.push_back(static_cast<float>(p.y()));
        buffers.owner.push_back(i);
      }
    }
    const flann::Matrix<float> data(buffers.xy.data(), buffers.owner.size(), 2);
    tree_ = std::make_unique<FlannTree>(data, flann::KDTreeSingleIndexParams(kLeafMaxSize, true));
    tree_->buildIndex();
  }

  const std::vector<Segment>& segments() const { return *m1_; }

  // Same contract as SegmentIndex::forEachNear.
  template <class F>
  void forEachNear(const Segment& q, std::vector<std::uint32_t>& stamp, std::uint32_t& epoch, F&& f) const {
    if (++epoch == 0) {
      std::fill(stamp.begin(), stamp.end(), 0u);
      epoch = 1;
    }
    StampResultSet<F> result(radius2_, buffers_->owner, stamp, epoch, f);
    const flann::SearchParams params(flann::FLANN_CHECKS_UNLIMITED, 0.0f, false);
    const Vec2 d = q.b - q.a;
    const int steps = 1 + static_cast<int>(d.norm() / spacing_);
    for (int k = 0; k <= steps; ++k) {
      const Vec2 p = q.a + d * (static_cast<double>(k) / steps);
      const float pt[2] = {static_cast<float>(p.x()), static_cast<float>(p.y())};
      tree_->findNeighbors(result, pt, params);
    }
  }

 private:
  const std::vector<Segment>* m1_;
  double spacing_;
  float radius2_;
  FlannBuffers* buffers_;
  std::unique_ptr<FlannTree> tree_;
};

// measureTransform with any index of the forEachNear kind, line for line; with Count, `*tested` also
// counts the pair tests made (the timed passes use Count = false).
template <bool Count, class Index>
double measureWith(const Index& index, const std::vector<Segment>& m2, const selfloc::Pose2& T,
                   const MatchTestOptions& options, EvaluationScratch& scratch, std::size_t* tested) {
  const auto& m1 = index.segments();
  scratch.reset(m1.size());
  const selfloc::SegmentTest test(options);
  selfloc::SegmentMatch m;
  std::size_t n = 0;
  for (const Segment& s : m2) {
    const Segment q = s.transformed(T);
    index.forEachNear(q, scratch.stamp, scratch.epoch, [&](std::uint32_t i) {
      if constexpr (Count) ++n;
      if (test(m1[i], q, m)) scratch.matched[i] += m.overlap;
    });
  }
  if constexpr (Count) *tested += n;
  double total = 0;
  for (std::size_t i = 0; i < m1.size(); ++i) total += std::min(scratch.matched[i], m1[i].length());
  return total;
}

// ---- the workload ----

struct Workload {
  std::string path;
  selfloc::laser::CarmenLog log;
  std::size_t pairs_all = 0;                     // P1 pairs, before leaving out the empty maps
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  std::vector<PartialMap> m1, m2;
  std::vector<std::vector<Candidate>> candidates;
  std::size_t total_candidates = 0;
  std::size_t m1_segments = 0, m2_segments = 0;
};

Workload* g_work = nullptr;
const MatchTestOptions kTest = MatcherOptions{}.test;
const double kMaxDistance = std::max(MatcherOptions{}.test.max_distance,
                                     MatcherOptions{}.refine.test.max_distance);
const double kRadius = kMaxDistance + kSpacing + kFloatSlack;
const double kNarrowRadius = kMaxDistance + 0.5 * kSpacing;

std::string resolveLog() {
  namespace fs = std::filesystem;
  const char* env = std::getenv("SELFLOC_LOG");
  const std::string name = env && *env ? env : "../shared/datasets/intel-corrected.log.gz";
  fs::path p(name);
  if (p.is_absolute()) return p.lexically_normal().string();
  const fs::path from_root = (fs::path(SELFLOC_SOURCE_DIR) / p).lexically_normal();
  if (fs::exists(from_root) || !fs::exists(p)) return from_root.string();
  return fs::absolute(p).lexically_normal().string();
}

std::unique_ptr<Workload> prepare(const std::string& path) {
  auto w = std::make_unique<Workload>();
  w->path = path;
  w->log = selfloc::laser::readCarmenLog(path);
  const auto pairs = selfloc::pairsOf(w->log, 1.0, 50);
  w->pairs_all = pairs.size();
  const MatcherOptions options;
  for (const auto& [i, j] : pairs) {
    PartialMap a = selfloc::laser::extractPartialMap(w->log.scans[i].scan);
    PartialMap b = selfloc::laser::extractPartialMap(w->log.scans[j].scan);
    if (a.segments.empty() || b.segments.empty()) continue;
    std::vector<Candidate> c;
    selfloc::pairCorners(
        selfloc::strongestCorners(selfloc::mergeCorners({selfloc::allCorners(a.segments, options.corners)}),
                                  options.max_corners),
        selfloc::strongestCorners(selfloc::mergeCorners({selfloc::allCorners(b.segments, options.corners)}),
                                  options.max_corners),
        options.generators.amplitude_tolerance, c);
    w->total_candidates += c.size();
    w->m1_segments += a.segments.size();
    w->m2_segments += b.segments.size();
    w->pairs.emplace_back(i, j);
    w->m1.push_back(std::move(a));
    w->m2.push_back(std::move(b));
    w->candidates.push_back(std::move(c));
  }
  return w;
}

// ---- one pass over every pair: the timed unit ----

enum class Way { Grid, Flann, Brute };
const char* wayName(Way w) { return w == Way::Grid ? "grid" : w == Way::Flann ? "flann" : "brute"; }

struct Pass {
  EvaluationScratch scratch;
  FlannBuffers buffers;
  std::vector<std::vector<double>> measures;  // per pair, per candidate
  std::size_t tested = 0;                     // pair tests (M1 segment x moved M2 segment) made
  explicit Pass(const Workload& w) : measures(w.pairs.size()) {
    for (std::size_t k = 0; k < w.pairs.size(); ++k) measures[k].resize(w.candidates[k].size());
  }
};

void runPair(const Workload& w, std::size_t k, Way way, double radius, Pass& pass, bool count) {
  const auto& s1 = w.m1[k].segments;
  const auto& s2 = w.m2[k].segments;
  const auto& cand = w.candidates[k];
  double* out = pass.measures[k].data();
  std::size_t* tested = count ? &pass.tested : nullptr;
  switch (way) {
    case Way::Grid: {
      const SegmentIndex index(s1, kMaxDistance);
      for (std::size_t c = 0; c < cand.size(); ++c)
        out[c] = count ? measureWith<true>(index, s2, cand[c].T_1_2, kTest, pass.scratch, tested)
                       : selfloc::measureTransform(index, s2, cand[c].T_1_2, kTest, pass.scratch);
      break;
    }
    case Way::Flann: {
      const FlannSegmentIndex index(s1, kMaxDistance, kSpacing, radius, pass.buffers);
      for (std::size_t c = 0; c < cand.size(); ++c)
        out[c] = count ? measureWith<true>(index, s2, cand[c].T_1_2, kTest, pass.scratch, tested)
                       : measureWith<false>(index, s2, cand[c].T_1_2, kTest, pass.scratch, nullptr);
      break;
    }
    case Way::Brute:
      for (std::size_t c = 0; c < cand.size(); ++c)
        out[c] = selfloc::measureTransformBruteForce(s1, s2, cand[c].T_1_2, kTest);
      if (count) pass.tested += cand.size() * s1.size() * s2.size();
      break;
  }
}

void runAll(const Workload& w, Way way, double radius, Pass& pass, bool count) {
  for (std::size_t k = 0; k < w.pairs.size(); ++k) runPair(w, k, way, radius, pass, count);
}

void BM_PerPair(benchmark::State& state, Way way) {
  const Workload& w = *g_work;
  Pass pass(w);
  for (auto _ : state) {
    runAll(w, way, kRadius, pass, false);
    benchmark::DoNotOptimize(pass.measures.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(w.total_candidates) * state.iterations());
  state.counters["pairs"] = static_cast<double>(w.pairs.size());
  state.counters["candidates"] = static_cast<double>(w.total_candidates);
}

void BM_Build(benchmark::State& state, Way way) {
  const Workload& w = *g_work;
  FlannBuffers buffers;
  for (auto _ : state) {
    for (std::size_t k = 0; k < w.pairs.size(); ++k) {
      if (way == Way::Grid) {
        const SegmentIndex index(w.m1[k].segments, kMaxDistance);
        benchmark::DoNotOptimize(&index);
      } else {
        const FlannSegmentIndex index(w.m1[k].segments, kMaxDistance, kSpacing, kRadius, buffers);
        benchmark::DoNotOptimize(&index);
      }
    }
    benchmark::ClobberMemory();
  }
  state.counters["pairs"] = static_cast<double>(w.pairs.size());
}

// The console reporter, also keeping each run's seconds per iteration for the summary.
class CapturingReporter : public benchmark::ConsoleReporter {
 public:
  std::map<std::string, std::vector<double>> seconds;  // benchmark name -> s per iteration, per repetition
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.run_type != Run::RT_Iteration || r.error_occurred || r.iterations == 0) continue;
      seconds[r.run_name.function_name].push_back(r.real_accumulated_time /
                                                  static_cast<double>(r.iterations));
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

std::string cpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(" \t", colon + 1));
    }
  return "unknown";
}

std::string nowUtc() {
  const std::time_t t = std::time(nullptr);
  char buf[64];
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", &tm);
  return buf;
}

double median(std::vector<double> v) {
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Candidates whose measure differs (==) between two passes.
std::size_t mismatches(const Pass& a, const Pass& b, double* worst) {
  std::size_t n = 0;
  for (std::size_t k = 0; k < a.measures.size(); ++k)
    for (std::size_t c = 0; c < a.measures[k].size(); ++c)
      if (a.measures[k][c] != b.measures[k][c]) {
        ++n;
        if (worst) *worst = std::max(*worst, std::abs(a.measures[k][c] - b.measures[k][c]));
      }
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string cpu = cpuModel();
  const std::string date = nowUtc();
  std::printf("segment_index_bench: spatial index of the transformation measure (grid vs FLANN vs brute)\n");
  std::printf("machine: %s; date: %s; one thread\n", cpu.c_str(), date.c_str());
  std::printf("FLANN %s KDTreeSingleIndex<L2_Simple<float>>, leaf_max_size %d; sample spacing %.2f m; "
              "max_distance %.3f m; radius %.3f m\n",
              FLANN_VERSION_, kLeafMaxSize, kSpacing, kMaxDistance, kRadius);

  const std::string path = resolveLog();
  if (!std::filesystem::exists(path)) {
    std::fprintf(stderr, "segment_index_bench: error: log not found: %s (set SELFLOC_LOG)\n", path.c_str());
    return 2;
  }
  std::unique_ptr<Workload> work;
  try {
    work = prepare(path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "segment_index_bench: error: %s\n", e.what());
    return 2;
  }
  g_work = work.get();
  const Workload& w = *work;
  const double np = static_cast<double>(w.pairs.size());
  std::printf("log: %s (%zu scans)\n", path.c_str(), w.log.scans.size());
  std::printf("P1 pairs: %zu (%zu with both maps non-empty, used); candidates: %zu (%.0f per pair); "
              "segments per map: M1 %.1f, M2 %.1f\n",
              w.pairs_all, w.pairs.size(), w.total_candidates, w.pairs.empty() ? 0.0 : w.total_candidates / np,
              w.pairs.empty() ? 0.0 : w.m1_segments / np, w.pairs.empty() ? 0.0 : w.m2_segments / np);
  std::fflush(stdout);
  if (w.pairs.empty() || w.total_candidates == 0) {
    std::fprintf(stderr, "segment_index_bench: error: the log gives no pair or no candidate\n");
    return 2;
  }

  benchmark::AddCustomContext("cpu_model", cpu);
  benchmark::AddCustomContext("date", date);
  benchmark::AddCustomContext("log", path);
  for (Way way : {Way::Grid, Way::Flann})
    benchmark::RegisterBenchmark((std::string("BM_Build/") + wayName(way)).c_str(), BM_Build, way)
        ->MinTime(0.5)
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);
  for (Way way : {Way::Grid, Way::Flann, Way::Brute})
    benchmark::RegisterBenchmark((std::string("BM_PerPair/") + wayName(way)).c_str(), BM_PerPair, way)
        ->MinTime(way == Way::Brute ? 2.0 : 1.0)
        ->Repetitions(3)
        ->ReportAggregatesOnly(false)
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);

  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  CapturingReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();

  // ---- the same measure three ways (untimed) ----
  Pass grid(w), flann(w), brute(w), narrow(w);
  runAll(w, Way::Grid, kRadius, grid, true);
  runAll(w, Way::Flann, kRadius, flann, true);
  runAll(w, Way::Brute, kRadius, brute, true);
  runAll(w, Way::Flann, kNarrowRadius, narrow, true);
  // And the engine's own measureTransform (runAll with count = false) against the instrumented copy.
  Pass engine(w);
  runAll(w, Way::Grid, kRadius, engine, false);
  double worst_narrow = 0;
  const std::size_t d_engine = mismatches(engine, grid, nullptr);
  const std::size_t d_brute = mismatches(grid, brute, nullptr);
  const std::size_t d_flann = mismatches(grid, flann, nullptr);
  const std::size_t d_narrow = mismatches(grid, narrow, &worst_narrow);
  const double nc = static_cast<double>(w.total_candidates);
  double moved = 0;  // moved M2 segments queried in one pass
  for (std::size_t k = 0; k < w.pairs.size(); ++k)
    moved += static_cast<double>(w.candidates[k].size() * w.m2[k].segments.size());

  // ---- summary ----
  std::printf("\n== summary (segment index; %s; %s; one thread, same process) ==\n", cpu.c_str(),
              date.c_str());
  std::printf("%zu pairs, %zu candidates; time per pair = build its index + evaluate all its candidates; "
              "median of %s\n",
              w.pairs.size(), w.total_candidates, "the repetitions");
  const auto sec = [&](const std::string& name) {
    const auto it = reporter.seconds.find(name);
    return it == reporter.seconds.end() ? -1.0 : median(it->second);
  };
  const double t_grid = sec("BM_PerPair/grid"), t_flann = sec("BM_PerPair/flann"),
               t_brute = sec("BM_PerPair/brute");
  const double b_grid = sec("BM_Build/grid"), b_flann = sec("BM_Build/flann");
  std::printf("%6s %16s %12s %14s %18s\n", "way", "ns/candidate", "us/pair", "build us/pair",
              "tests/M2 segment");
  const auto row = [&](const char* name, double t, double b, std::size_t tested) {
    if (t < 0) {
      std::printf("%6s %16s\n", name, "(not run)");
      return;
    }
    char build[32] = "-";
    if (b >= 0) std::snprintf(build, sizeof build, "%.1f", 1e6 * b / np);
    std::printf("%6s %16.1f %12.1f %14s %18.2f\n", name, 1e9 * t / nc, 1e6 * t / np, build,
                static_cast<double>(tested) / moved);
  };
  row("grid", t_grid, b_grid, grid.tested);
  row("flann", t_flann, b_flann, flann.tested);
  row("brute", t_brute, -1, brute.tested);
  if (t_grid > 0 && t_flann > 0 && t_brute > 0) {
    std::printf("time ratio grid/FLANN = %.3f (grid %.2fx faster than FLANN)\n", t_grid / t_flann,
                t_flann / t_grid);
    std::printf("time ratio grid/brute = %.3f (grid %.2fx faster than brute force)\n", t_grid / t_brute,
                t_brute / t_grid);
  }
  std::printf("measures differing from the grid's (==, of %zu): brute force %zu, FLANN %zu, "
              "engine measureTransform vs the bench's copy %zu\n",
              w.total_candidates, d_brute, d_flann, d_engine);
  std::printf("FLANN with the narrower radius max_distance + spacing/2 = %.3f m (untimed): %zu differ "
              "(largest difference %.4f m), %.2f tests/M2 segment\n",
              kNarrowRadius, d_narrow, worst_narrow, static_cast<double>(narrow.tested) / moved);
  const bool same = d_brute == 0 && d_flann == 0 && d_engine == 0;
  std::printf("identical measures grid = brute = FLANN: %s\n", same ? "yes" : "NO");
  return same ? 0 : 1;
}
