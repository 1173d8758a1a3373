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
//   flann  a FLANN kd-tree (KDTreeSingleIndex, exact, L2_Simple<float>) over points sampled along M1's
//          segments (spacing h at most, endpoints included, each tagged with its segment). A moved M2
//          segment is sampled the same way and each sample radius-searched (findNeighbors with a result
//          set that dedupes the hits' segments with a stamp array); the segments found get exactly
//          measureTransform's tests and accumulation (per M1 segment, in M2 order, clamped, summed).
//          Radius = max_distance + h (+1 mm for float rounding): a point of the M2 segment within
//          max_distance of an M1 segment has an M2 sample within h/2 of it, the distance to a segment is
//          1-Lipschitz, so that sample is within max_distance + h/2 of the M1 segment, whose nearest M1
//          sample is at most h/2 further. The segments found are thus a superset of those that can pass
//          the tests, and the measure must equal the grid's exactly. (The narrower radius
//          max_distance + h/2 has no such guarantee; the summary counts the measures it gets wrong.)
//          Two settings are timed: "flann" (h = 0.25 m, FLANN's default leaf_max_size 10, the issue's
//          suggestion) and "flann_tuned" (the fastest of a sweep, see kTunedSpacing);
//   brute  measureTransformBruteForce: every M1 segment against every moved M2 segment.
// Building the index is part of the cost of a pair: one benchmark iteration = every pair once, each
// pair = build its index (grid, flann) + evaluate all its candidates. BM_Build/* times the builds alone.
// Repetitions are randomly interleaved (the machine's cores are shared) and the summary takes their
// median. After the benchmarks the summary (stdout) gives ns per candidate evaluation and per pair for
// each way, the time ratios grid/other, the M1 segments tested per moved M2 segment, and how many
// candidates' measures differ from the grid's (compared exactly, ==); exit status 1 when any differs.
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

#include "bench_log.h"
#include "engine/matching/candidates.h"
#include "engine/matching/corner.h"
#include "engine/matching/evaluation.h"
#include "engine/matching/matcher.h"
#include "robot/io/machine_info.h"
#include "robot/protocols/pairs_protocol.h"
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

// flann_tuned: the fastest of a sweep (2026-12-12, same machine, interleaved) of spacing
// {0.25, 0.5, 0.75, 1} m x leaf_max_size {1, 2, 4, 10, 20}, then spacing {1.5, 2, 3} m at leaf 10/20, on
// this workload: fewer, sparser samples win until the wider radius brings too many segments (the grid was
// 2.1x faster than the best of them, 3.1x than 0.25 m / leaf 10, 4.5x than the worst).
constexpr double kTunedSpacing = 1.0;
constexpr int kTunedLeaf = 10;
constexpr double kFloatSlack = 1e-3;  // metres added to the radius for float coordinates

// ---- the FLANN index ----

using FlannDistance = flann::L2_Simple<float>;  // squared Euclidean, no unrolling (2-D points)
using FlannTree = flann::KDTreeSingleIndex<FlannDistance>;

// Caller-owned sample arrays, reused from one build to the next (a small advantage to FLANN: the grid
// allocates its arrays anew per build); the tree itself is built anew per pair.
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
  FlannSegmentIndex(const std::vector<Segment>& m1, double spacing, int leaf_max_size, double radius,
                    FlannBuffers& buffers)
      : m1_(&m1), spacing_(spacing), radius2_(static_cast<float>(radius * radius)), buffers_(&buffers) {
    buffers.xy.clear();
    buffers.owner.clear();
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
    tree_ = std::make_unique<FlannTree>(data, flann::KDTreeSingleIndexParams(leaf_max_size, true));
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

enum class Kind { Grid, Flann, Brute };
struct Way {
  std::string name;
  Kind kind = Kind::Grid;
  double spacing = 0;  // FLANN: metres between samples (at most)
  int leaf = 0;        // FLANN: leaf_max_size
  double radius = 0;   // FLANN: search radius, metres
};
Way flannWay(const std::string& name, double spacing, int leaf, bool guaranteed = true) {
  return {name, Kind::Flann, spacing, leaf,
          guaranteed ? kMaxDistance + spacing + kFloatSlack : kMaxDistance + 0.5 * spacing};
}

struct Pass {
  EvaluationScratch scratch;
  FlannBuffers buffers;
  std::vector<std::vector<double>> measures;  // per pair, per candidate
  std::size_t tested = 0;                     // pair tests (M1 segment x moved M2 segment) made
  explicit Pass(const Workload& w) : measures(w.pairs.size()) {
    for (std::size_t k = 0; k < w.pairs.size(); ++k) measures[k].resize(w.candidates[k].size());
  }
};

// One pair: build the index of M1 (grid, FLANN) and measure every candidate. With count, the
// instrumented copy of measureTransform also counts the pair tests (untimed passes only).
void runPair(const Workload& w, std::size_t k, const Way& way, Pass& pass, bool count) {
  const auto& s1 = w.m1[k].segments;
  const auto& s2 = w.m2[k].segments;
  const auto& cand = w.candidates[k];
  double* out = pass.measures[k].data();
  switch (way.kind) {
    case Kind::Grid: {
      const SegmentIndex index(s1, kMaxDistance, 1.0, /*grid_above=*/0);  // the grid itself
      for (std::size_t c = 0; c < cand.size(); ++c)
        out[c] = count ? measureWith<true>(index, s2, cand[c].T_1_2, kTest, pass.scratch, &pass.tested)
                       : selfloc::measureTransform(index, s2, cand[c].T_1_2, kTest, pass.scratch);
      break;
    }
    case Kind::Flann: {
      const FlannSegmentIndex index(s1, way.spacing, way.leaf, way.radius, pass.buffers);
      for (std::size_t c = 0; c < cand.size(); ++c)
        out[c] = count ? measureWith<true>(index, s2, cand[c].T_1_2, kTest, pass.scratch, &pass.tested)
                       : measureWith<false>(index, s2, cand[c].T_1_2, kTest, pass.scratch, nullptr);
      break;
    }
    case Kind::Brute:
      for (std::size_t c = 0; c < cand.size(); ++c)
        out[c] = selfloc::measureTransformBruteForce(s1, s2, cand[c].T_1_2, kTest);
      if (count) pass.tested += cand.size() * s1.size() * s2.size();
      break;
  }
}

void runAll(const Workload& w, const Way& way, Pass& pass, bool count) {
  for (std::size_t k = 0; k < w.pairs.size(); ++k) runPair(w, k, way, pass, count);
}

void BM_PerPair(benchmark::State& state, Way way) {
  const Workload& w = *g_work;
  Pass pass(w);
  for (auto _ : state) {
    runAll(w, way, pass, false);
    benchmark::DoNotOptimize(pass.measures.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(w.total_candidates) * state.iterations());
  state.counters["pairs"] = static_cast<double>(w.pairs.size());
}

void BM_Build(benchmark::State& state, Way way) {
  const Workload& w = *g_work;
  FlannBuffers buffers;
  for (auto _ : state) {
    for (std::size_t k = 0; k < w.pairs.size(); ++k) {
      if (way.kind == Kind::Grid) {
        const SegmentIndex index(w.m1[k].segments, kMaxDistance, 1.0, /*grid_above=*/0);
        benchmark::DoNotOptimize(&index);
      } else {
        const FlannSegmentIndex index(w.m1[k].segments, way.spacing, way.leaf, way.radius, buffers);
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
  const std::string cpu = selfloc::cpuModel();
  const std::string date = nowUtc();
  // grid first: the ratios below are grid time / other time.
  const std::vector<Way> ways = {
      {"grid", Kind::Grid},
      flannWay("flann", 0.25, 10),  // the suggestion: 0.25 m samples, FLANN's default leaf size
      flannWay("flann_tuned", kTunedSpacing, kTunedLeaf),
      {"brute", Kind::Brute},
  };
  std::printf("segment_index_bench: spatial index of the transformation measure (grid vs FLANN vs brute)\n");
  std::printf("machine: %s; date: %s; one thread\n", cpu.c_str(), date.c_str());
  std::printf("grid: SegmentIndex, cell 1 m, max_distance %.3f m\n", kMaxDistance);
  for (const Way& way : ways)
    if (way.kind == Kind::Flann)
      std::printf("%s: FLANN %s KDTreeSingleIndex<L2_Simple<float>>, leaf_max_size %d, sample spacing "
                  "%.2f m, radius %.3f m\n",
                  way.name.c_str(), FLANN_VERSION_, way.leaf, way.spacing, way.radius);

  const std::string path = resolveBenchLog();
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
  const double nc = static_cast<double>(w.total_candidates);
  std::printf("log: %s (%zu scans)\n", path.c_str(), w.log.scans.size());
  std::printf("P1 pairs: %zu (%zu with both maps non-empty, used); candidates: %zu (%.0f per pair); "
              "segments per map: M1 %.1f, M2 %.1f\n",
              w.pairs_all, w.pairs.size(), w.total_candidates, w.pairs.empty() ? 0.0 : nc / np,
              w.pairs.empty() ? 0.0 : static_cast<double>(w.m1_segments) / np,
              w.pairs.empty() ? 0.0 : static_cast<double>(w.m2_segments) / np);
  std::fflush(stdout);
  if (w.pairs.empty() || w.total_candidates == 0) {
    std::fprintf(stderr, "segment_index_bench: error: the log gives no pair or no candidate\n");
    return 2;
  }

  benchmark::AddCustomContext("cpu_model", cpu);
  benchmark::AddCustomContext("date", date);
  benchmark::AddCustomContext("log", path);
  for (const Way& way : ways)
    if (way.kind != Kind::Brute)
      benchmark::RegisterBenchmark(("BM_Build/" + way.name).c_str(), BM_Build, way)
          ->MinTime(0.5)
          ->Repetitions(3)
          ->UseRealTime()
          ->Unit(benchmark::kMicrosecond);
  for (const Way& way : ways)
    benchmark::RegisterBenchmark(("BM_PerPair/" + way.name).c_str(), BM_PerPair, way)
        ->MinTime(way.kind == Kind::Brute ? 1.0 : 0.5)
        ->Repetitions(5)
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);

  // Repetitions randomly interleaved by default (the 2 cores are shared: a burst of other work then
  // spreads over every way instead of landing on one); a later --benchmark_enable_random_interleaving
  // on the command line overrides it.
  std::vector<char*> args(argv, argv + argc);
  std::string interleave = "--benchmark_enable_random_interleaving=true";
  args.insert(args.begin() + 1, interleave.data());
  int nargs = static_cast<int>(args.size());
  benchmark::Initialize(&nargs, args.data());
  if (benchmark::ReportUnrecognizedArguments(nargs, args.data())) return 1;
  CapturingReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();

  // ---- the same measure every way (untimed) ----
  double moved = 0;  // moved M2 segments queried in one pass
  for (std::size_t k = 0; k < w.pairs.size(); ++k)
    moved += static_cast<double>(w.candidates[k].size() * w.m2[k].segments.size());
  Pass engine(w);
  runAll(w, ways.front(), engine, false);  // the engine's measureTransform itself
  std::vector<std::unique_ptr<Pass>> passes;
  for (const Way& way : ways) {
    passes.push_back(std::make_unique<Pass>(w));
    runAll(w, way, *passes.back(), true);
  }
  const Way narrow_way = flannWay("flann", 0.25, 10, false);
  Pass narrow(w);
  runAll(w, narrow_way, narrow, true);

  // ---- summary ----
  const auto sec = [&](const std::string& name) {
    const auto it = reporter.seconds.find(name);
    return it == reporter.seconds.end() ? -1.0 : median(it->second);
  };
  std::printf("\n== summary (segment index; %s; %s; one thread, same process) ==\n", cpu.c_str(),
              date.c_str());
  std::printf("%zu pairs, %zu candidates. Per pair = build the index of M1 + measure all the pair's "
              "candidates; median over the repetitions.\n",
              w.pairs.size(), w.total_candidates);
  std::printf("%12s %14s %10s %14s %17s %15s %9s\n", "way", "ns/candidate", "us/pair", "build us/pair",
              "tests/M2 segment", "time grid/way", "differ");
  const double t_grid = sec("BM_PerPair/" + ways.front().name);
  bool same = mismatches(engine, *passes.front(), nullptr) == 0;
  for (std::size_t i = 0; i < ways.size(); ++i) {
    const Way& way = ways[i];
    const double t = sec("BM_PerPair/" + way.name), b = sec("BM_Build/" + way.name);
    const std::size_t differ = mismatches(*passes.front(), *passes[i], nullptr);
    same = same && differ == 0;
    char ns[32] = "(not run)", us[32] = "-", build[32] = "-", ratio[32] = "-";
    if (t > 0) {
      std::snprintf(ns, sizeof ns, "%.1f", 1e9 * t / nc);
      std::snprintf(us, sizeof us, "%.1f", 1e6 * t / np);
      if (t_grid > 0) std::snprintf(ratio, sizeof ratio, "%.3f", t_grid / t);
    }
    if (b > 0) std::snprintf(build, sizeof build, "%.2f", 1e6 * b / np);
    std::printf("%12s %14s %10s %14s %17.2f %15s %9zu\n", way.name.c_str(), ns, us, build,
                static_cast<double>(passes[i]->tested) / moved, ratio, differ);
  }
  for (std::size_t i = 1; i < ways.size(); ++i) {
    const double t = sec("BM_PerPair/" + ways[i].name);
    if (t > 0 && t_grid > 0)
      std::printf("grid/%s time ratio %.3f: the grid is %.2fx %s\n", ways[i].name.c_str(), t_grid / t,
                  t_grid < t ? t / t_grid : t_grid / t, t_grid < t ? "faster" : "SLOWER");
  }
  double worst = 0;
  const std::size_t d_narrow = mismatches(*passes.front(), narrow, &worst);
  std::printf("differ = candidates whose measure is not == the grid's, of %zu; the engine's "
              "measureTransform vs the bench's instrumented copy: %zu\n",
              w.total_candidates, mismatches(engine, *passes.front(), nullptr));
  std::printf("flann with the narrower radius max_distance + spacing/2 = %.3f m (no superset guarantee; "
              "untimed): %zu differ (largest difference %.4f m), %.2f tests/M2 segment\n",
              narrow_way.radius, d_narrow, worst, static_cast<double>(narrow.tested) / moved);
  std::printf("identical measures grid = brute force = FLANN on every candidate: %s\n", same ? "yes" : "NO");
  return same ? 0 : 1;
}
