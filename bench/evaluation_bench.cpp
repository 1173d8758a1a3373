// Protocol P4 (BENCHMARK.md) for the transformation-evaluation kernel: Matcher::evaluate at 1, 2, ...
// threads (the matcher's own task_arena) on the real candidate lists of protocol P1's pairs, plus the
// time of a whole Matcher::match per pair (segment extraction of both scans included) at 1 thread.
//
// Input: the CARMEN log named by the environment variable SELFLOC_LOG (absolute, or relative to the
// repository root; a relative path that is not there is tried from the working directory too), default
// ../shared/datasets/intel-corrected.log.gz beside the repository. Parsing and the preparation below
// are not timed.
//
// Preparation, as Matcher::match builds its corner candidates for MatcherOptions{} (method "all", no
// prior; the segment-end candidates and the screening of match() are left out): for each P1 pair
// (i, j) (j the first later scan >= 1 m from i, j - i <= 50) both partial maps (extractPartialMap), the
// corners of both (allCorners with MatcherOptions{}.corners, merged and capped at the max_corners
// the strongest like match() does), their pairings (pairCorners with
// MatcherOptions{}.generators.amplitude_tolerance) and the SegmentIndex of M1
// (max_distance = max(test.max_distance, refine.test.max_distance)).
//
// BM_Evaluate/threads:T   one iteration = Matcher::evaluate(index, m2, candidates, top) over every pair,
//                         top = 8 * refine_top as in match();
//                         items_per_second = candidates per second (wall clock).
// BM_MatchPair            one iteration = one pair (each pair exactly once): extraction of both scans +
//                         Matcher::match at 1 thread; counters median_us / mean_us per pair.
// After the benchmarks a summary on stdout gives the speed-up of every thread count against 1 thread
// (same process) and checks that every thread count returns the same top list (indices and measures,
// compared exactly) as evaluateSerial; the exit status is 1 when any differs.
#include <benchmark/benchmark.h>
#include <oneapi/tbb/version.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "bench_log.h"
#include "robot/io/machine_info.h"
#include "robot/protocols/pairs_protocol.h"
#include "engine/matching/candidates.h"
#include "engine/matching/corner.h"
#include "engine/matching/evaluation.h"
#include "engine/matching/matcher.h"
#include "sensors/laser/carmen_log.h"
#include "sensors/laser/segment_extraction.h"

namespace {

using selfloc::Candidate;
using selfloc::Matcher;
using selfloc::MatcherOptions;
using selfloc::PartialMap;
using selfloc::ScoredCandidate;
using selfloc::SegmentIndex;

// What Matcher::match asks evaluate for: 8 * refine_top.
const std::size_t kTop = 8 * MatcherOptions{}.refine_top;

struct Workload {
  std::string path;
  selfloc::laser::CarmenLog log;
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  std::vector<PartialMap> m1, m2;             // per pair; never resized after the indices are built
  std::vector<std::vector<Candidate>> candidates;
  std::vector<SegmentIndex> index;            // over m1[k].segments
  std::size_t total_candidates = 0;
};

Workload* g_work = nullptr;
double g_match_median_us = -1, g_match_mean_us = -1;




std::unique_ptr<Workload> prepare(const std::string& path) {
  auto w = std::make_unique<Workload>();
  w->path = path;
  w->log = selfloc::laser::readCarmenLog(path);
  w->pairs = selfloc::pairsOf(w->log, 1.0, 50);
  const MatcherOptions options;
  const double max_distance = std::max(options.test.max_distance, options.refine.test.max_distance);
  const std::size_t n = w->pairs.size();
  w->m1.reserve(n), w->m2.reserve(n), w->candidates.reserve(n), w->index.reserve(n);
  for (const auto& [i, j] : w->pairs) {
    w->m1.push_back(selfloc::laser::extractPartialMap(w->log.scans[i].scan));
    w->m2.push_back(selfloc::laser::extractPartialMap(w->log.scans[j].scan));
    const auto& s1 = w->m1.back().segments;
    const auto& s2 = w->m2.back().segments;
    std::vector<Candidate> c;
    if (!s1.empty() && !s2.empty())  // match() returns before generating anything otherwise
      selfloc::pairCorners(
          selfloc::strongestCorners(selfloc::mergeCorners({selfloc::allCorners(s1, options.corners)}), options.max_corners),
          selfloc::strongestCorners(selfloc::mergeCorners({selfloc::allCorners(s2, options.corners)}), options.max_corners),
          options.generators.amplitude_tolerance, c);
    w->total_candidates += c.size();
    w->candidates.push_back(std::move(c));
  }
  for (std::size_t k = 0; k < n; ++k) w->index.emplace_back(w->m1[k].segments, max_distance);
  return w;
}

Matcher makeMatcher(int threads) {
  MatcherOptions o;
  o.threads = threads;
  return Matcher(o);
}

void BM_Evaluate(benchmark::State& state) {
  const Workload& w = *g_work;
  const Matcher matcher = makeMatcher(static_cast<int>(state.range(0)));
  std::size_t kept = 0;
  for (auto _ : state) {
    for (std::size_t k = 0; k < w.pairs.size(); ++k) {
      auto top = matcher.evaluate(w.index[k], w.m2[k].segments, w.candidates[k], kTop);
      kept += top.size();
      benchmark::DoNotOptimize(top.data());
    }
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(w.total_candidates) * state.iterations());
  state.counters["arena_threads"] = matcher.threads();
  state.counters["candidates_per_iter"] = static_cast<double>(w.total_candidates);
  state.counters["pairs"] = static_cast<double>(w.pairs.size());
  benchmark::DoNotOptimize(kept);
}

void BM_MatchPair(benchmark::State& state) {
  const Workload& w = *g_work;
  const Matcher matcher = makeMatcher(1);
  std::vector<double> us;
  us.reserve(static_cast<std::size_t>(state.max_iterations));
  std::size_t k = 0;
  using Clock = std::chrono::steady_clock;
  for (auto _ : state) {
    const auto [i, j] = w.pairs[k++ % w.pairs.size()];
    const auto t0 = Clock::now();
    const PartialMap m1 = selfloc::laser::extractPartialMap(w.log.scans[i].scan);
    const PartialMap m2 = selfloc::laser::extractPartialMap(w.log.scans[j].scan);
    auto r = matcher.match(m1, m2);
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    benchmark::DoNotOptimize(r);
  }
  std::vector<double> sorted = us;
  std::sort(sorted.begin(), sorted.end());
  const std::size_t n = sorted.size();
  double med = 0, mean = 0;
  if (n) {
    med = n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
    for (double v : us) mean += v;
    mean /= static_cast<double>(n);
  }
  g_match_median_us = med, g_match_mean_us = mean;
  state.counters["median_us"] = med;
  state.counters["mean_us"] = mean;
}

// The console reporter, also keeping each evaluation run's candidates per second for the summary.
class CapturingReporter : public benchmark::ConsoleReporter {
 public:
  std::map<int, std::vector<double>> rates;  // threads -> items_per_second of each repetition
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.run_type != Run::RT_Iteration || r.error_occurred) continue;
      const std::string name = r.benchmark_name();
      const std::string prefix = "BM_Evaluate/threads:";
      if (name.rfind(prefix, 0) != 0) continue;
      const auto it = r.counters.find("items_per_second");
      if (it == r.counters.end()) continue;
      rates[std::stoi(name.substr(prefix.size()))].push_back(it->second.value);
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

std::vector<int> threadCounts(unsigned hw) {
  std::vector<int> t{1, 2};
  if (hw > 2) {
    for (int k = 4; k < static_cast<int>(hw); k *= 2) t.push_back(k);
    t.push_back(static_cast<int>(hw));
  }
  return t;
}

bool sameTop(const std::vector<ScoredCandidate>& a, const std::vector<ScoredCandidate>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k)
    if (a[k].index != b[k].index || a[k].measure != b[k].measure) return false;
  return true;
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

}  // namespace

int main(int argc, char** argv) {
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const std::vector<int> threads = threadCounts(hw);
  std::string thread_list;
  for (int t : threads) thread_list += (thread_list.empty() ? "" : ",") + std::to_string(t);
  const std::string tbb_version =
      std::to_string(TBB_VERSION_MAJOR) + "." + std::to_string(TBB_VERSION_MINOR);

  std::printf("evaluation_bench: protocol P4, transformation-evaluation kernel\n");
  std::printf("machine: %s, %u hardware threads\n", selfloc::cpuModel().c_str(), hw);
  std::printf("thread counts: %s\n", thread_list.c_str());
  std::printf("oneTBB: %s\n", tbb_version.c_str());

  const std::string path = resolveBenchLog();
  if (!std::filesystem::exists(path)) {
    std::fprintf(stderr, "evaluation_bench: error: log not found: %s (set SELFLOC_LOG)\n", path.c_str());
    return 2;
  }
  std::unique_ptr<Workload> work;
  try {
    work = prepare(path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "evaluation_bench: error: %s\n", e.what());
    return 2;
  }
  g_work = work.get();
  std::printf("log: %s (%zu scans)\n", path.c_str(), work->log.scans.size());
  std::printf("P1 pairs: %zu, candidates per evaluation pass: %zu (%.0f per pair), top %zu, "
              "max_corners %zu\n",
              work->pairs.size(), work->total_candidates,
              work->pairs.empty() ? 0.0
                                  : static_cast<double>(work->total_candidates) /
                                        static_cast<double>(work->pairs.size()),
              kTop, MatcherOptions{}.max_corners);
  std::fflush(stdout);
  if (work->pairs.empty() || work->total_candidates == 0) {
    std::fprintf(stderr, "evaluation_bench: error: the log gives no pair or no candidate\n");
    return 2;
  }

  benchmark::AddCustomContext("cpu_model", selfloc::cpuModel());
  benchmark::AddCustomContext("thread_counts", thread_list);
  benchmark::AddCustomContext("onetbb", tbb_version);
  benchmark::AddCustomContext("log", path);
  auto* evaluate = benchmark::RegisterBenchmark("BM_Evaluate", BM_Evaluate);
  for (int t : threads) evaluate->Arg(t);
  // Named BM_Evaluate/threads:T; at least 2 s each so that every thread count runs several passes.
  evaluate->ArgName("threads")->MinTime(2.0)->UseRealTime()->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_MatchPair", BM_MatchPair)
      ->Iterations(static_cast<benchmark::IterationCount>(work->pairs.size()))
      ->UseRealTime()
      ->Unit(benchmark::kMicrosecond);

  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  CapturingReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();

  // ---- summary ----
  std::printf("\n== summary (P4, transformation evaluation; %s, %u hardware threads, oneTBB %s) ==\n",
              selfloc::cpuModel().c_str(), hw, tbb_version.c_str());
  std::printf("%zu pairs, %zu candidates per pass\n", work->pairs.size(), work->total_candidates);
  const auto one = reporter.rates.find(1);
  std::printf("%8s %16s %9s %11s\n", "threads", "candidates/s", "speed-up", "efficiency");
  for (int t : threads) {
    const auto it = reporter.rates.find(t);
    if (it == reporter.rates.end()) {
      std::printf("%8d %16s\n", t, "(not run)");
      continue;
    }
    const double rate = mean(it->second);
    if (one != reporter.rates.end() && mean(one->second) > 0) {
      const double s = rate / mean(one->second);
      std::printf("%8d %16.0f %8.2fx %10.0f%%\n", t, rate, s, 100.0 * s / t);
    } else {
      std::printf("%8d %16.0f %9s %11s\n", t, rate, "-", "-");
    }
  }

  // Identical results: every thread count against evaluateSerial, on every pair.
  const MatcherOptions defaults;
  std::vector<std::vector<ScoredCandidate>> serial;
  serial.reserve(work->pairs.size());
  for (std::size_t k = 0; k < work->pairs.size(); ++k)
    serial.push_back(selfloc::evaluateSerial(work->index[k], work->m2[k].segments, work->candidates[k],
                                             defaults.test, kTop));
  bool all_same = true;
  for (int t : threads) {
    const Matcher matcher = makeMatcher(t);
    std::size_t differ = 0, first = 0;
    for (std::size_t k = 0; k < work->pairs.size(); ++k)
      if (!sameTop(matcher.evaluate(work->index[k], work->m2[k].segments, work->candidates[k], kTop),
                   serial[k]))
        if (differ++ == 0) first = k;
    if (differ == 0) {
      std::printf("threads %d: top-%zu lists identical to evaluateSerial on all %zu pairs\n", t, kTop,
                  work->pairs.size());
    } else {
      all_same = false;
      std::printf("threads %d: top-%zu lists DIFFER from evaluateSerial on %zu of %zu pairs "
                  "(first: pair %zu = scans %zu, %zu)\n",
                  t, kTop, differ, work->pairs.size(), first, work->pairs[first].first,
                  work->pairs[first].second);
    }
  }
  std::printf("identical at every thread count: %s\n", all_same ? "yes" : "NO");
  if (g_match_median_us >= 0)
    std::printf("Matcher::match per pair (extraction of both scans included, 1 thread, method %s): "
                "median %.0f us, mean %.0f us\n",
                defaults.method.name().c_str(), g_match_median_us, g_match_mean_us);
  else
    std::printf("Matcher::match per pair: (not run)\n");
  return all_same ? 0 : 1;
}
