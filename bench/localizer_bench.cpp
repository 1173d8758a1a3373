// Protocol P4 (BENCHMARK.md) for the voting localizer (paper section 2.4): the hypothesis Gaussian
// summation (sumGaussians) and a whole VotingLocalizer::localize at 1, 2, ... threads, on the queries
// of protocol P2 (scans i with i mod 10 = 1, one scan each) in the map of the log's even scans.
//
// Input: $SELFLOC_LOG (see bench_log.h), default the intel log. Building the map and each query's
// hypotheses is not timed.
//
// BM_SumGaussians/threads:T  one iteration = sumGaussians over every query's hypotheses, in an arena
//                            of T threads; items_per_second = hypotheses per second.
// BM_Localize/threads:T      one iteration = localize() of every query (extraction not included).
// After the benchmarks a summary gives each kernel's speed-up against 1 thread (same process) and
// checks that every thread count gives the same surfaces and the same poses, exactly; the exit status
// is 1 when any differs.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <tbb/task_arena.h>

#include "bench_log.h"
#include "engine/localization/voting_localizer.h"
#include "robot/protocols/relocalize_protocol.h"

namespace {

using namespace selfloc;

struct Workload {
  std::unique_ptr<VotingLocalizer> localizer;
  std::vector<PartialMap> queries;
  std::vector<std::vector<Hypothesis>> hypotheses;
  std::size_t total_hypotheses = 0;
};

Workload* g_work = nullptr;
std::map<std::string, std::map<int, double>> g_seconds;  // kernel -> threads -> seconds per iteration

std::unique_ptr<Workload> prepare(const std::string& path) {
  auto w = std::make_unique<Workload>();
  const laser::CarmenLog log = laser::readCarmenLog(path);
  CompleteMap map = buildCompleteMap(log, {});
  w->localizer = std::make_unique<VotingLocalizer>(std::move(map.segments));
  const LocalizerOptions& o = w->localizer->options();
  for (std::size_t i = 1; i < log.scans.size(); i += 10) {
    PartialMap q = queryMap(log, i, 1, {});
    if (q.segments.empty()) continue;
    auto h = cornerHypotheses(w->localizer->mapCorners(),
                              strongestCorners(allCorners(q.segments, o.partial_corners), o.max_partial_corners), o);
    w->total_hypotheses += h.size();
    w->hypotheses.push_back(std::move(h));
    w->queries.push_back(std::move(q));
  }
  return w;
}

void BM_SumGaussians(benchmark::State& state) {
  const Workload& w = *g_work;
  tbb::task_arena arena(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    arena.execute([&] {
      for (const auto& h : w.hypotheses) {
        Surface s = sumGaussians(h, w.localizer->grid(), w.localizer->options());
        benchmark::DoNotOptimize(s.value.data());
      }
    });
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(w.total_hypotheses) * state.iterations());
  state.counters["queries"] = static_cast<double>(w.queries.size());
}

void BM_Localize(benchmark::State& state) {
  const Workload& w = *g_work;
  LocalizerOptions o = w.localizer->options();
  o.threads = static_cast<int>(state.range(0));
  const VotingLocalizer loc(w.localizer->mapSegments(), o);
  for (auto _ : state)
    for (const auto& q : w.queries) benchmark::DoNotOptimize(loc.localize(q));
  state.SetItemsProcessed(static_cast<std::int64_t>(w.queries.size()) * state.iterations());
}

// Records seconds per iteration of each run, for the summary.
class Recorder : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.run_type != Run::RT_Iteration || r.iterations == 0) continue;
      const std::string name = r.benchmark_name();
      const auto slash = name.find('/');
      const int threads = std::stoi(name.substr(name.rfind(':') + 1));
      g_seconds[name.substr(0, slash)][threads] = r.GetAdjustedRealTime() / 1e9;  // ns by default
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

bool identicalAcrossThreads(const Workload& w, int max_threads) {
  bool same = true;
  tbb::task_arena one(1);
  for (int t = 2; t <= max_threads; ++t) {
    tbb::task_arena many(t);
    LocalizerOptions o1 = w.localizer->options(), ot = o1;
    o1.threads = 1, ot.threads = t;
    const VotingLocalizer l1(w.localizer->mapSegments(), o1), lt(w.localizer->mapSegments(), ot);
    for (std::size_t k = 0; k < w.queries.size(); ++k) {
      Surface a, b;
      one.execute([&] { a = sumGaussians(w.hypotheses[k], w.localizer->grid(), o1); });
      many.execute([&] { b = sumGaussians(w.hypotheses[k], w.localizer->grid(), o1); });
      const auto ra = l1.localize(w.queries[k]), rb = lt.localize(w.queries[k]);
      if (a.value != b.value || ra.pose.x != rb.pose.x || ra.pose.y != rb.pose.y ||
          ra.pose.theta != rb.pose.theta || ra.score != rb.score) {
        std::printf("DIFFERENT at %d threads, query %zu\n", t, k);
        same = false;
      }
    }
  }
  return same;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string path = resolveBenchLog();
  std::printf("log: %s\n", path.c_str());
  auto work = prepare(path);
  g_work = work.get();
  std::printf("map: %zu segments, %zu corners, array %ld x %ld cells; %zu queries, %zu hypotheses\n",
              work->localizer->mapSegments().size(), work->localizer->mapCorners().size(),
              work->localizer->grid().width, work->localizer->grid().height, work->queries.size(),
              work->total_hypotheses);
  const int max_threads = std::max(2, static_cast<int>(std::thread::hardware_concurrency()));
  for (int t = 1; t <= max_threads; t *= 2) {
    benchmark::RegisterBenchmark("BM_SumGaussians", BM_SumGaussians)->Arg(t)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark("BM_Localize", BM_Localize)->Arg(t)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond);
  }
  benchmark::Initialize(&argc, argv);
  Recorder recorder;
  benchmark::RunSpecifiedBenchmarks(&recorder);
  benchmark::Shutdown();
  std::printf("\nP4 speed-up against 1 thread (same process):\n");
  for (const auto& [kernel, by_threads] : g_seconds) {
    const auto base = by_threads.find(1);
    if (base == by_threads.end()) continue;
    for (const auto& [t, s] : by_threads)
      std::printf("  %-16s threads %d: %.2fx (efficiency %.0f%%)\n", kernel.c_str(), t, base->second / s,
                  100.0 * base->second / s / t);
  }
  const bool same = identicalAcrossThreads(*work, max_threads);
  std::printf("results identical at every thread count: %s\n", same ? "yes" : "NO");
  return same ? 0 : 1;
}
