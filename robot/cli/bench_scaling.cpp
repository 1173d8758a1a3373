#include "robot/cli/bench_scaling.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <span>
#include <thread>
#include <time.h>

#include "engine/cooperative/distributed_filter.h"
#include "engine/error.h"
#include "engine/localization/voting_localizer.h"
#include "engine/matching/candidates.h"
#include "engine/matching/corner.h"
#include "engine/matching/evaluation.h"
#include "engine/matching/matcher.h"
#include "engine/vision/moment_image.h"
#include "robot/cli/bench_limits.h"
#include "robot/io/atomic_file.h"
#include "robot/io/machine_info.h"
#include "robot/protocols/integrate_log.h"
#include "robot/protocols/pairs_protocol.h"
#include "robot/protocols/relocalize_protocol.h"
#include "sensors/laser/carmen_log.h"
#include "sensors/laser/segment_extraction.h"
#include "sensors/sim/floor_plan.h"
#include "sensors/sim/laser_sim.h"

namespace selfloc::bench {

namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double processCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Wall time and the CPU time of the whole process over the same interval: their ratio is how many
// cores the pass actually got (under load from other processes, fewer than it has threads).
struct Timed {
  double wall = 0, cpu = 0;
};
struct Stopwatch {
  Clock::time_point wall0 = Clock::now();
  double cpu0 = processCpuSeconds();
  Timed stop() const { return {secondsSince(wall0), processCpuSeconds() - cpu0}; }
};

double medianOf(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}


// Every k-th element so that `want` of them cover the whole log (0: all).
template <class T>
std::vector<T> spread(const std::vector<T>& all, std::size_t want) {
  if (want == 0 || want >= all.size()) return all;
  std::vector<T> out;
  for (std::size_t k = 0; k < want; ++k) out.push_back(all[k * all.size() / want]);
  return out;
}

// ---- the generated building: used when no log is there ----

// A 24 m x 14 m floor: a corridor along y = 6..8 with doorways to five rooms, furniture, and a route
// through every room. Its scans carry the true poses as reference, as the corrected logs do.
sim::FloorPlan generatedPlan() {
  sim::FloorPlan p;
  const auto wall = [&](double x1, double y1, double x2, double y2) { p.walls.push_back({Vec2(x1, y1), Vec2(x2, y2)}); };
  wall(0, 0, 24, 0), wall(24, 0, 24, 14), wall(24, 14, 0, 14), wall(0, 14, 0, 0);
  wall(0, 6, 3, 6), wall(4, 6, 11, 6), wall(12, 6, 19, 6), wall(20, 6, 24, 6);  // corridor, south side
  wall(0, 8, 6, 8), wall(7, 8, 15, 8), wall(16, 8, 24, 8);                      // corridor, north side
  wall(8, 0, 8, 6), wall(16, 0, 16, 6), wall(11, 8, 11, 14);                    // room dividers
  wall(20, 14, 24, 10);                                                         // a slanted corner
  const double deg = 3.14159265358979 / 180;
  p.boxes = {{Vec2(2, 2), 0.5, 0.3, 10 * deg}, {Vec2(13, 3), 0.4, 0.4, 30 * deg}, {Vec2(21, 2), 0.6, 0.3, -20 * deg},
             {Vec2(3, 11), 0.4, 0.8, 0}, {Vec2(19, 11), 0.5, 0.5, 45 * deg}};
  const double route[][2] = {{1.5, 7}, {3.5, 7},   {3.5, 3.5},  {5.5, 2.5},  {3.5, 3.5},  {3.5, 7},  {6.5, 7},
                             {6.5, 11}, {8.5, 12}, {6.5, 11},   {6.5, 7},    {11.5, 7},   {11.5, 3}, {13.5, 1.5},
                             {11.5, 3}, {11.5, 7}, {15.5, 7},   {15.5, 11},  {13, 12},    {15.5, 11}, {15.5, 7},
                             {19.5, 7}, {19.5, 3.5}, {22.5, 4}, {19.5, 3.5}, {19.5, 7},   {22.5, 7}};
  for (const auto& w : route) p.waypoints.push_back(Vec2(w[0], w[1]));
  return p;
}

laser::CarmenLog generatedLog() {
  sim::LaserSimOptions o;
  o.seed = 18;
  laser::CarmenLog log = sim::simulateLog(generatedPlan(), o);
  log.path = "generated";
  return log;
}

// ---- the kernels: one pass at T threads, its outputs kept per T for the identity check ----

struct Kernel {
  KernelScaling info;
  std::function<Timed(int)> pass;          // one pass at T threads; returns its timed part
  std::function<bool(int)> sameAsOne;      // the last pass at T gave the 1-thread pass's outputs
  std::function<double()> serialSeconds;   // measured serial time of a 1-thread pass (may be empty)
};

// What Matcher::match asks the evaluation for (8 * refine_top).
Kernel evaluationKernel(const laser::CarmenLog& log, const ScalingOptions& o, int max_threads) {
  struct State {
    std::vector<PartialMap> m1, m2;
    std::vector<std::vector<Candidate>> candidates;
    std::vector<std::unique_ptr<SegmentIndex>> index;
    std::vector<std::unique_ptr<Matcher>> matcher;                 // per thread count
    std::vector<std::vector<std::vector<ScoredCandidate>>> out;    // per thread count, per pair
    std::size_t top = 0;
  };
  auto st = std::make_shared<State>();
  const MatcherOptions defaults;
  st->top = 8 * defaults.refine_top;
  const double max_distance = std::max(defaults.test.max_distance, defaults.refine.test.max_distance);
  const auto pairs = spread(pairsOf(log, 1.0, 50), o.pairs);
  std::size_t total = 0, tests = 0, matches = 0, m2_segments = 0;
  for (const auto& [i, j] : pairs) {
    PartialMap a = laser::extractPartialMap(log.scans[i].scan), b = laser::extractPartialMap(log.scans[j].scan);
    if (a.segments.empty() || b.segments.empty()) continue;
    std::vector<Candidate> c;
    pairCorners(strongestCorners(mergeCorners({allCorners(a.segments, defaults.corners)}), defaults.max_corners),
                strongestCorners(mergeCorners({allCorners(b.segments, defaults.corners)}), defaults.max_corners),
                defaults.generators.amplitude_tolerance, c);
    if (c.empty()) continue;
    st->m1.push_back(std::move(a));
    st->m2.push_back(std::move(b));
    st->candidates.push_back(std::move(c));
  }
  if (st->candidates.empty()) throw InvalidArgument(log.path + ": no P1 pair with corner candidates to evaluate");
  for (std::size_t k = 0; k < st->m1.size(); ++k) {
    st->index.push_back(std::make_unique<SegmentIndex>(st->m1[k].segments, max_distance));
    // The work estimate: segment pairs the index hands the tests, counted on every candidate.
    std::vector<std::uint32_t> stamp(st->m1[k].segments.size(), 0);
    std::uint32_t epoch = 0;
    const SegmentTest test(defaults.test);
    SegmentMatch match;
    for (const Candidate& c : st->candidates[k]) {
      for (const Segment& s : st->m2[k].segments) {
        const Segment moved = s.transformed(c.T_1_2);
        st->index[k]->forEachNear(moved, stamp, epoch, [&](std::uint32_t i) {
          ++tests;
          if (test(st->m1[k].segments[i], moved, match)) ++matches;
        });
      }
      m2_segments += st->m2[k].segments.size();
    }
    total += st->candidates[k].size();
  }
  st->matcher.resize(static_cast<std::size_t>(max_threads) + 1);
  st->out.resize(static_cast<std::size_t>(max_threads) + 1);
  for (int t = 1; t <= max_threads; ++t) {
    MatcherOptions mo;
    mo.threads = t;
    st->matcher[static_cast<std::size_t>(t)] = std::make_unique<Matcher>(mo);
  }
  Kernel k;
  k.info.name = "evaluation";
  k.info.description = "Matcher::evaluate (section 4) on the corner candidates of " + std::to_string(st->m1.size()) +
                       " P1 pairs of " + log.path;
  k.info.unit = "candidates/s";
  k.info.items_per_pass = total;
  // Moving an M2 segment: 16 flops; a pair the index hands over: the direction test, ~8 flops (most
  // pairs stop there); a pair that passes every test: ~40 more (distances, overlap, the sum).
  const double per = 1.0 / static_cast<double>(total);
  k.info.flops_per_item = (8.0 * static_cast<double>(tests) + 40.0 * static_cast<double>(matches) +
                           16.0 * static_cast<double>(m2_segments)) * per;
  // Everything a pair touches (two maps, the index, the candidates) stays in cache: only the
  // candidate's pose is read once.
  k.info.bytes_per_item = sizeof(Candidate);
  k.info.diagnostics.push_back({"pairs", static_cast<double>(st->m1.size())});
  k.info.diagnostics.push_back({"candidates_per_pair", static_cast<double>(total) / static_cast<double>(st->m1.size())});
  k.info.diagnostics.push_back({"segment_pairs_per_candidate", static_cast<double>(tests) * per});
  k.info.diagnostics.push_back({"segment_matches_per_candidate", static_cast<double>(matches) * per});
  // The price of one fork-join as Matcher::evaluate does it (2 chunks a thread, a reduction), with no
  // work in it: against the time of one evaluate call, the share task granularity costs.
  {
    tbb::task_arena arena(max_threads);
    const int calls = 2000;
    const auto t0 = Clock::now();
    for (int c = 0; c < calls; ++c)
      arena.execute([&] {
        const std::size_t chunks = 2 * static_cast<std::size_t>(max_threads);
        volatile std::size_t sink = tbb::parallel_reduce(
            tbb::blocked_range<std::size_t>(0, chunks, 1), std::size_t{0},
            [](const tbb::blocked_range<std::size_t>& r, std::size_t acc) { return acc + r.size(); },
            [](std::size_t a, std::size_t b) { return a + b; }, tbb::simple_partitioner());
        (void)sink;
      });
    k.info.diagnostics.push_back({"fork_join_us", 1e6 * secondsSince(t0) / calls});
  }
  // Task granularity: each pair's candidates cut in c equal chunks (what Matcher::evaluate does with
  // c = 2 per thread), every chunk timed alone at one thread (the fastest of reps + 1), then scheduled
  // on 2 workers in order, each chunk to the first free one (as work stealing would at best). The sum
  // over pairs of the chunks' times against the sum of the makespans is the speed-up at 2 threads that
  // the chunking alone allows.
  for (const std::size_t chunks : {std::size_t{2}, std::size_t{4}, std::size_t{8}}) {
    double total = 0, makespan = 0;
    for (std::size_t p = 0; p < st->m1.size(); ++p) {
      const auto& c = st->candidates[p];
      double worker[2] = {0, 0};
      for (std::size_t q = 0; q < chunks; ++q) {
        const std::span<const Candidate> part(c.data() + q * c.size() / chunks, (q + 1) * c.size() / chunks - q * c.size() / chunks);
        double best = 1e300;
        for (int r = 0; r <= o.reps; ++r) {
          const auto t0 = Clock::now();
          volatile std::size_t sink = evaluateSerial(*st->index[p], st->m2[p].segments, part, defaults.test, st->top).size();
          (void)sink;
          best = std::min(best, secondsSince(t0));
        }
        total += best;
        *std::min_element(worker, worker + 2) += best;
      }
      makespan += std::max(worker[0], worker[1]);
    }
    k.info.diagnostics.push_back({"chunking_speedup_2_at_" + std::to_string(chunks) + "_chunks", total / makespan});
  }
  k.pass = [st](int t) {
    auto& out = st->out[static_cast<std::size_t>(t)];
    out.resize(st->m1.size());
    const Matcher& m = *st->matcher[static_cast<std::size_t>(t)];
    const Stopwatch sw;
    for (std::size_t p = 0; p < st->m1.size(); ++p)
      out[p] = m.evaluate(*st->index[p], st->m2[p].segments, st->candidates[p], st->top);
    return sw.stop();
  };
  k.sameAsOne = [st](int t) {
    const auto &a = st->out[1], &b = st->out[static_cast<std::size_t>(t)];
    if (a.size() != b.size()) return false;
    for (std::size_t p = 0; p < a.size(); ++p) {
      if (a[p].size() != b[p].size()) return false;
      for (std::size_t r = 0; r < a[p].size(); ++r)
        if (a[p][r].index != b[p][r].index || a[p][r].measure != b[p][r].measure) return false;
    }
    return true;
  };
  return k;
}

Kernel gaussianKernel(const laser::CarmenLog& log, const ScalingOptions& o, int max_threads) {
  struct State {
    std::unique_ptr<VotingLocalizer> localizer;
    std::vector<std::vector<Hypothesis>> hypotheses;
    std::vector<std::unique_ptr<tbb::task_arena>> arena;
    std::vector<std::vector<std::vector<double>>> out;  // per thread count, per query: the surface
  };
  auto st = std::make_shared<State>();
  CompleteMap map = buildCompleteMap(log, {});
  if (map.segments.empty()) throw InvalidArgument(log.path + ": the even scans give no map to localize in");
  st->localizer = std::make_unique<VotingLocalizer>(std::move(map.segments));
  const LocalizerOptions& lo = st->localizer->options();
  std::vector<std::size_t> queries;
  for (std::size_t i = 1; i < log.scans.size(); i += 10) queries.push_back(i);
  std::size_t total = 0, occupied = 0;
  const SurfaceGrid& g = st->localizer->grid();
  for (std::size_t i : spread(queries, o.queries)) {
    const PartialMap q = queryMap(log, i, 1, {});
    if (q.segments.empty()) continue;
    auto h = cornerHypotheses(st->localizer->mapCorners(),
                              strongestCorners(allCorners(q.segments, lo.partial_corners), lo.max_partial_corners), lo);
    if (h.empty()) continue;
    std::vector<long> cells;
    for (const Hypothesis& x : h)
      if (const long c = g.cellOf(x.pose.translation()); c >= 0) cells.push_back(c);
    std::sort(cells.begin(), cells.end());
    occupied += static_cast<std::size_t>(std::unique(cells.begin(), cells.end()) - cells.begin());
    total += h.size();
    st->hypotheses.push_back(std::move(h));
  }
  if (st->hypotheses.empty()) throw InvalidArgument(log.path + ": no P2 query gives hypotheses");
  st->arena.resize(static_cast<std::size_t>(max_threads) + 1);
  st->out.resize(static_cast<std::size_t>(max_threads) + 1);
  for (int t = 1; t <= max_threads; ++t) st->arena[static_cast<std::size_t>(t)] = std::make_unique<tbb::task_arena>(t);
  const long side = 2 * static_cast<long>(std::floor(lo.gaussian_cutoff * lo.sigma / g.cell)) + 1;
  const double cells = static_cast<double>(g.width * g.height), nq = static_cast<double>(st->hypotheses.size());
  Kernel k;
  k.info.name = "gaussian";
  k.info.description = "sumGaussians (section 2.4) on the hypotheses of " + std::to_string(st->hypotheses.size()) +
                       " P2 queries, " + std::to_string(g.width) + " x " + std::to_string(g.height) + " cells";
  k.info.unit = "hypotheses/s";
  k.info.items_per_pass = total;
  const double per = 1.0 / static_cast<double>(total);
  // Each occupied cell adds its side x side kernel (a multiply and an add per cell); the surface and
  // the per-cell weights are zeroed, written and read back: 3 x 8 bytes a cell of the array.
  k.info.flops_per_item = 2.0 * static_cast<double>(side * side) * static_cast<double>(occupied) * per;
  k.info.bytes_per_item = (24.0 * cells * nq + 40.0 * static_cast<double>(total)) * per;
  k.info.diagnostics.push_back({"queries", nq});
  k.info.diagnostics.push_back({"hypotheses_per_query", static_cast<double>(total) / nq});
  k.info.diagnostics.push_back({"occupied_cells_per_query", static_cast<double>(occupied) / nq});
  k.info.diagnostics.push_back({"bands_per_query", static_cast<double>((g.height + 15) / 16)});
  // The serial part of sumGaussians, replayed (the fastest of reps + 1 runs): zeroing the surface and
  // the per-cell weights (two arrays of the grid's size) and adding the weights per cell in hypothesis
  // order (the cells themselves are found in parallel), which run on one thread whatever the arena.
  {
    std::vector<std::vector<long>> cells_of(st->hypotheses.size());
    for (std::size_t q = 0; q < st->hypotheses.size(); ++q)
      for (const Hypothesis& x : st->hypotheses[q]) cells_of[q].push_back(g.cellOf(x.pose.translation()));
    double zeroing = 1e300, splatting = 1e300;
    for (int r = 0; r <= o.reps; ++r) {
      double z = 0, a = 0;
      for (std::size_t q = 0; q < st->hypotheses.size(); ++q) {
        const auto t0 = Clock::now();
        std::vector<double> surface(static_cast<std::size_t>(g.width * g.height), 0.0), splat(surface.size(), 0.0);
        const auto t1 = Clock::now();
        const auto& hyp = st->hypotheses[q];
        for (std::size_t h = 0; h < hyp.size(); ++h)
          if (const long c = cells_of[q][h]; c >= 0) splat[static_cast<std::size_t>(c)] += hyp[h].weight;
        volatile double sink = splat[splat.size() / 2] + surface[0];
        (void)sink;
        z += std::chrono::duration<double>(t1 - t0).count();
        a += secondsSince(t1);
      }
      zeroing = std::min(zeroing, z);
      splatting = std::min(splatting, a);
    }
    k.info.diagnostics.push_back({"serial_zeroing_seconds", zeroing});
    k.info.diagnostics.push_back({"serial_splat_seconds", splatting});
    k.serialSeconds = [zeroing, splatting] { return zeroing + splatting; };
  }
  k.pass = [st](int t) {
    auto& out = st->out[static_cast<std::size_t>(t)];
    out.resize(st->hypotheses.size());
    const Stopwatch sw;
    st->arena[static_cast<std::size_t>(t)]->execute([&] {
      for (std::size_t q = 0; q < st->hypotheses.size(); ++q)
        out[q] = sumGaussians(st->hypotheses[q], st->localizer->grid(), st->localizer->options()).value;
    });
    return sw.stop();
  };
  k.sameAsOne = [st](int t) { return st->out[1] == st->out[static_cast<std::size_t>(t)]; };
  return k;
}

// A floor-like frame: smooth blotches, grain and a few uniform rectangles.
cv::Mat floorFrame(int w, int h, int seed) {
  cv::RNG rng(static_cast<std::uint64_t>(seed));
  cv::Mat coarse(std::max(1, h / 16), std::max(1, w / 16), CV_32FC3), field, grain(h, w, CV_32FC3), frame;
  rng.fill(coarse, cv::RNG::UNIFORM, 60.0, 190.0);
  cv::resize(coarse, field, {w, h}, 0, 0, cv::INTER_CUBIC);
  rng.fill(grain, cv::RNG::NORMAL, 0.0, 12.0);
  cv::Mat(field + grain).convertTo(frame, CV_8UC3);
  cv::rectangle(frame, cv::Rect(w / 8, h / 7, w / 5, h / 5), cv::Scalar(40, 60, 160), cv::FILLED);
  cv::rectangle(frame, cv::Rect(w / 2, h / 3, w / 6, h / 3), cv::Scalar(150, 150, 150), cv::FILLED);
  return frame;
}

Kernel momentKernel(const ScalingOptions& o, int max_threads) {
  struct State {
    std::vector<cv::Mat> frames;
    std::vector<std::unique_ptr<MomentKernel>> kernel;
    std::vector<std::vector<MomentImage>> out;
  };
  auto st = std::make_shared<State>();
  for (int f = 0; f < o.frames; ++f) st->frames.push_back(floorFrame(o.image_width_px, o.image_height_px, 100 + f));
  st->kernel.resize(static_cast<std::size_t>(max_threads) + 1);
  st->out.resize(static_cast<std::size_t>(max_threads) + 1);
  for (int t = 1; t <= max_threads; ++t)
    st->kernel[static_cast<std::size_t>(t)] = std::make_unique<MomentKernel>(MomentImageOptions{o.window_px, 4, t});
  Kernel k;
  k.info.name = "moments";
  k.info.description = "MomentKernel::dense (eq. 9) on " + std::to_string(o.frames) + " RGB frames of " +
                       std::to_string(o.image_width_px) + " x " + std::to_string(o.image_height_px) + ", window " +
                       std::to_string(o.window_px);
  k.info.unit = "pixels/s";
  k.info.items_per_pass = static_cast<std::size_t>(o.frames) * static_cast<std::size_t>(o.image_width_px) *
                          static_cast<std::size_t>(o.image_height_px);
  // Per pixel: 3 bytes read, 2 x 3 floats written (the column sums stay in cache). Per channel: the
  // column update (~10 integer operations), the window sum of 4 powers (4 K adds), eq. 9 (~15).
  k.info.bytes_per_item = 3.0 + 24.0;
  k.info.flops_per_item = 3.0 * (10.0 + 4.0 * o.window_px + 15.0);
  k.info.diagnostics.push_back({"bands_per_frame", static_cast<double>((o.image_height_px + 47) / 48)});
  k.pass = [st](int t) {
    auto& out = st->out[static_cast<std::size_t>(t)];
    out.resize(st->frames.size());
    const Stopwatch sw;
    for (std::size_t f = 0; f < st->frames.size(); ++f) {
      const cv::Mat& m = st->frames[f];
      const ImageView8 view{m.data, m.cols, m.rows, 3, static_cast<std::ptrdiff_t>(m.step[0])};
      st->kernel[static_cast<std::size_t>(t)]->dense(view, out[f]);
    }
    return sw.stop();
  };
  k.sameAsOne = [st](int t) {
    const auto &a = st->out[1], &b = st->out[static_cast<std::size_t>(t)];
    for (std::size_t f = 0; f < a.size(); ++f)
      if (a[f].mean != b[f].mean || a[f].moment4 != b[f].moment4) return false;
    return a.size() == b.size();
  };
  return k;
}

// The fleet of section 5 in one process: step 1 on the measuring robot, step 2 (every robot's column)
// and step 3 (every robot's O(n) update) split over the robots in an arena of T threads; each robot's
// computation is its own, so the result does not depend on the split.
Kernel cooperativeKernel(const ScalingOptions& o, int max_threads) {
  using namespace coop;
  struct State {
    std::vector<PoseVec> poses;
    std::vector<Measurement> measurements;
    std::size_t grain = 8;
    std::vector<std::unique_ptr<tbb::task_arena>> arena;
    std::vector<std::vector<double>> out;  // per thread count: every robot's pose, covariance, rows
    double serial_seconds = 0;
  };
  auto st = std::make_shared<State>();
  st->grain = o.robot_grain;
  const int n = o.robots;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> place(0.0, 50.0), heading(-3.0, 3.0);
  for (int r = 0; r < n; ++r) st->poses.push_back(PoseVec(place(rng), place(rng), heading(rng)));
  std::uniform_int_distribution<int> robot(0, n - 1);
  std::normal_distribution<double> noise(0.0, 0.02);
  Mat3 cov = Mat3::Zero();
  cov.diagonal() << 0.05 * 0.05, 0.05 * 0.05, 0.02 * 0.02;
  for (int m = 0; m < o.measurements; ++m) {
    const int i = robot(rng);
    int j = robot(rng);
    if (j == i) j = (i + 1) % n;
    const Pose2 T = toPose(st->poses[static_cast<std::size_t>(i)]).inverse() * toPose(st->poses[static_cast<std::size_t>(j)]);
    st->measurements.push_back(relativePose(i, j, Pose2(T.x + noise(rng), T.y + noise(rng), T.theta + noise(rng)), cov));
  }
  st->arena.resize(static_cast<std::size_t>(max_threads) + 1);
  st->out.resize(static_cast<std::size_t>(max_threads) + 1);
  for (int t = 1; t <= max_threads; ++t) st->arena[static_cast<std::size_t>(t)] = std::make_unique<tbb::task_arena>(t);
  Kernel k;
  k.info.name = "cooperative";
  k.info.description = "distributed update (eqs. 23-25) of all " + std::to_string(n) + " robots of a fleet, " +
                       std::to_string(o.measurements) + " relative-pose measurements, " +
                       std::to_string(o.robot_grain) + " robots a task";
  k.info.unit = "blocks/s";  // one block: sigma_kl of one robot k and one robot l updated (eq. 25)
  k.info.items_per_pass = static_cast<std::size_t>(o.measurements) * static_cast<std::size_t>(n) * static_cast<std::size_t>(n);
  // Per block: sigma_kl read and written (2 x 72 bytes; v_l is shared by all k and stays in cache);
  // w (3x3) times v_l (3x3), 27 multiply-adds, and the subtraction: 63 flops.
  k.info.bytes_per_item = 144.0;
  k.info.flops_per_item = 63.0;
  k.info.diagnostics.push_back({"robots", static_cast<double>(n)});
  k.info.diagnostics.push_back({"tasks_per_step", std::ceil(static_cast<double>(n) / static_cast<double>(o.robot_grain))});
  k.info.diagnostics.push_back({"state_megabytes", static_cast<double>(n) * n * 72.0 / 1e6});
  k.pass = [st, n](int t) {
    DistributedFilterOptions fo;
    fo.threads = 1;
    std::vector<DistributedRobot> fleet;
    fleet.reserve(static_cast<std::size_t>(n));
    Mat3 c0 = Mat3::Zero();
    c0.diagonal() << 0.3 * 0.3, 0.3 * 0.3, 0.1 * 0.1;
    for (int r = 0; r < n; ++r) fleet.emplace_back(r, n, st->poses[static_cast<std::size_t>(r)], c0, fo);
    std::vector<ColumnTerm> columns(static_cast<std::size_t>(n));
    tbb::task_arena& arena = *st->arena[static_cast<std::size_t>(t)];
    const std::size_t grain = st->grain;
    double serial = 0;
    const Stopwatch sw;
    for (const Measurement& m : st->measurements) {
      const auto t0 = Clock::now();
      const RobotState observed = fleet[static_cast<std::size_t>(m.robot_j)].state();
      const BroadcastTerms b = fleet[static_cast<std::size_t>(m.robot_i)].broadcast(m, &observed);
      serial += secondsSince(t0);
      arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, fleet.size(), grain), [&](const tbb::blocked_range<std::size_t>& r) {
          for (std::size_t l = r.begin(); l != r.end(); ++l) columns[l] = fleet[l].column(b);
        }, tbb::simple_partitioner());
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, fleet.size(), grain), [&](const tbb::blocked_range<std::size_t>& r) {
          for (std::size_t l = r.begin(); l != r.end(); ++l) fleet[l].update(b, std::span<const ColumnTerm>(columns));
        }, tbb::simple_partitioner());
      });
    }
    const Timed seconds = sw.stop();
    if (t == 1) st->serial_seconds = serial;
    auto& out = st->out[static_cast<std::size_t>(t)];
    out.clear();
    for (const auto& r : fleet) {
      out.insert(out.end(), r.pose().data(), r.pose().data() + 3);
      out.insert(out.end(), r.covariance().data(), r.covariance().data() + 9);
      for (int l = 0; l < n; ++l) {
        const Mat3 s = r.crossCovariance(l, fleet[static_cast<std::size_t>(l)].factor());
        out.insert(out.end(), s.data(), s.data() + 9);
      }
    }
    return seconds;
  };
  k.sameAsOne = [st](int t) { return st->out[1] == st->out[static_cast<std::size_t>(t)]; };
  k.serialSeconds = [st] { return st->serial_seconds; };
  return k;
}

// ---- whole commands ----

bool samePoses(const std::vector<Pose2>& a, const std::vector<Pose2>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k)
    if (a[k].x != b[k].x || a[k].y != b[k].y || a[k].theta != b[k].theta) return false;
  return true;
}

std::vector<CommandScaling> timeCommands(const laser::CarmenLog& log, const ScalingOptions& o,
                                         const std::function<void(const std::string&)>& say) {
  std::vector<CommandScaling> out;
  auto timed = [](const std::function<std::vector<Pose2>(int)>& f, CommandScaling& c) {
    std::vector<Pose2> r[3];
    Timed s[3];
    for (int t : {1, 2}) {
      const Stopwatch sw;
      r[t] = f(t);
      s[t] = sw.stop();
    }
    c.seconds_1 = s[1].wall, c.seconds_2 = s[2].wall;
    c.cores_1 = s[1].cpu / s[1].wall, c.cores_2 = s[2].cpu / s[2].wall;
    c.speedup = c.seconds_2 > 0 ? c.seconds_1 / c.seconds_2 : 0;
    c.identical = samePoses(r[1], r[2]);
  };
  {
    CommandScaling c;
    c.name = "pairs";
    c.workload = "P1, prior none, the first " + std::to_string(o.command_pairs) + " pairs";
    say("command pairs");
    timed([&](int t) {
      PairsOptions po;
      po.threads = t;
      po.limit = o.command_pairs;
      std::vector<Pose2> est;
      for (const auto& p : runPairs(log, po).outcomes) est.push_back(p.estimate);
      return est;
    }, c);
    out.push_back(c);
  }
  {
    CommandScaling c;
    c.name = "relocalize";
    c.workload = "P2, one scan a query, the first " + std::to_string(o.command_queries) + " queries (map included)";
    say("command relocalize");
    timed([&](int t) {
      RelocalizeOptions ro;
      ro.threads = t;
      ro.limit = o.command_queries;
      std::vector<Pose2> est;
      for (const auto& q : runRelocalize(log, ro).outcomes) est.push_back(q.estimate);
      return est;
    }, c);
    out.push_back(c);
  }
  {
    CommandScaling c;
    laser::CarmenLog head = log;
    if (head.scans.size() > o.command_scans) head.scans.resize(o.command_scans);
    c.name = "integrate";
    c.workload = "P3, the first " + std::to_string(head.scans.size()) + " scans";
    say("command integrate");
    timed([&](int t) {
      IntegrateOptions io;
      io.threads = t;
      return integrateLog(head, io).poses;
    }, c);
    out.push_back(c);
  }
  return out;
}

}  // namespace

void ScalingOptions::validate() const {
  auto bad = [](const std::string& option, const std::string& rule) {
    throw InvalidArgument("bench scaling: --" + option + " " + rule);
  };
  if (log.empty()) bad("log", "must name a CARMEN log or 'generated'");
  if (threads_max < 0 || threads_max > 256) bad("threads-max", "must be in [0, 256] (0: the hardware's cores)");
  if (reps < 1 || reps > 1000) bad("reps", "must be in [1, 1000]");
  if (image_width_px < 16 || image_height_px < 16 || image_width_px > 8192 || image_height_px > 8192)
    bad("width/--height", "must be in [16, 8192] pixels");
  if (frames < 1) bad("frames", "must be >= 1");
  if (window_px < 1 || window_px > MomentImageOptions::kMaxWindow || window_px % 2 == 0)
    bad("window", "must be odd and in [1, " + std::to_string(MomentImageOptions::kMaxWindow) + "]");
  if (robots < 2 || robots > 20000) bad("robots", "must be in [2, 20000]");
  if (measurements < 1) bad("measurements", "must be >= 1");
  if (robot_grain < 1) bad("robot-grain", "must be >= 1");
  if (!(stream_mb >= 0.1 && stream_mb <= 16384)) bad("stream-mb", "must be in [0.1, 16384]");
  if (!(fma_gflop > 0 && fma_gflop <= 1000)) bad("fma-gflop", "must be in (0, 1000]");
}

ScalingReport runScaling(const ScalingOptions& options, const std::function<void(const std::string&)>& progress) {
  options.validate();
  auto say = [&](const std::string& s) {
    if (progress) progress(s);
  };
  ScalingReport rep;
  rep.machine = cpuModel();
  rep.hardware_threads = std::max(1u, std::thread::hardware_concurrency());
  rep.load_before = loadAverage();
  rep.reps = options.reps;
  const int N = options.threads_max > 0 ? options.threads_max : static_cast<int>(rep.hardware_threads);

  laser::CarmenLog log;
  if (options.log == "generated" || (options.fallback_to_generated && !std::filesystem::exists(options.log))) {
    if (options.log != "generated") say(options.log + " is not there: using the generated building");
    log = generatedLog();
  } else {
    say("reading " + options.log);
    log = laser::readCarmenLog(options.log);
  }
  rep.log = log.path;

  say("preparing the kernels");
  std::vector<Kernel> kernels;
  kernels.push_back(evaluationKernel(log, options, N));
  kernels.push_back(gaussianKernel(log, options, N));
  kernels.push_back(momentKernel(options, N));
  kernels.push_back(cooperativeKernel(options, N));

  // The limits first, then every kernel, repetitions interleaving the thread counts.
  rep.limits.fma_isa = fmaIsa();
  for (int t = 1; t <= N; ++t) {
    say("limits at " + std::to_string(t) + " thread(s)");
    rep.limits.threads.push_back(t);
    rep.limits.triad_gbps.push_back(measureTriadGbps(t, static_cast<std::size_t>(options.stream_mb * 1e6), options.reps));
    rep.limits.fma_gflops.push_back(measureFmaGflops(t, options.fma_gflop, options.reps));
  }
  for (Kernel& k : kernels) {
    say("kernel " + k.info.name);
    KernelScaling& info = k.info;
    info.rep_throughput.assign(static_cast<std::size_t>(N), {});
    std::vector<std::vector<double>> cores(static_cast<std::size_t>(N));
    for (int t = 1; t <= N; ++t) k.pass(t);  // warm-up: arenas, workspaces, caches
    for (int t = 2; t <= N; ++t) info.identical = info.identical && k.sameAsOne(t);
    for (int r = 0; r < options.reps; ++r)
      for (int t = 1; t <= N; ++t) {
        const Timed s = k.pass(t);
        info.rep_throughput[static_cast<std::size_t>(t - 1)].push_back(static_cast<double>(info.items_per_pass) / s.wall);
        cores[static_cast<std::size_t>(t - 1)].push_back(s.cpu / s.wall);
        if (t > 1) info.identical = info.identical && k.sameAsOne(t);
      }
    for (int t = 1; t <= N; ++t) {
      const double tp = medianOf(info.rep_throughput[static_cast<std::size_t>(t - 1)]);
      info.threads.push_back(t);
      info.throughput.push_back(tp);
      info.speedup.push_back(tp / info.throughput.front());
      info.efficiency.push_back(info.speedup.back() / t);
      const auto& reps_t = info.rep_throughput[static_cast<std::size_t>(t - 1)];
      info.throughput_best.push_back(*std::max_element(reps_t.begin(), reps_t.end()));
      info.speedup_best.push_back(info.throughput_best.back() / info.throughput_best.front());
      info.cores_used.push_back(medianOf(cores[static_cast<std::size_t>(t - 1)]));
      // Throughput per core actually received, against 1 thread: the kernel's own scaling, apart
      // from the CPU time other processes took.
      info.cpu_efficiency.push_back(tp / info.cores_used.back() / (info.throughput.front() / info.cores_used.front()));
      info.speedup_max = std::max(info.speedup_max, info.speedup.back());
      const std::size_t i = static_cast<std::size_t>(t - 1);
      info.bandwidth_fraction.push_back(info.bytes_per_item * tp / (rep.limits.triad_gbps[i] * 1e9));
      info.arithmetic_fraction.push_back(info.flops_per_item * tp / (rep.limits.fma_gflops[i] * 1e9));
    }
    info.bound = info.bandwidth_fraction.back() >= info.arithmetic_fraction.back() ? "memory" : "arithmetic";
    // Amdahl's law from a measured serial time: the speed-up at 2 threads if the rest scaled perfectly.
    if (k.serialSeconds) {
      const double serial = k.serialSeconds() * info.throughput.front() / static_cast<double>(info.items_per_pass);
      info.diagnostics.push_back({"serial_fraction", serial});
      info.diagnostics.push_back({"amdahl_speedup_2", 1.0 / (serial + (1.0 - serial) / 2.0)});
    }
  }
  rep.kernels.reserve(kernels.size());
  for (Kernel& k : kernels) rep.kernels.push_back(k.info);
  if (options.commands) rep.commands = timeCommands(log, options, say);
  rep.load_after = loadAverage();
  return rep;
}

std::string scalingTable(const ScalingReport& r) {
  std::string s;
  char line[512];
  std::snprintf(line, sizeof line, "P4 thread scaling: %s, %u hardware threads, log %s, %d repetitions (median), load %.2f -> %.2f\n",
                r.machine.c_str(), r.hardware_threads, r.log.c_str(), r.reps, r.load_before, r.load_after);
  s += line;
  s += "limits (best repetition):\n  threads  triad GB/s  FMA GFLOP/s (" + r.limits.fma_isa + ")\n";
  for (std::size_t i = 0; i < r.limits.threads.size(); ++i) {
    std::snprintf(line, sizeof line, "  %7d  %10.2f  %11.2f\n", r.limits.threads[i], r.limits.triad_gbps[i], r.limits.fma_gflops[i]);
    s += line;
  }
  s += "kernel        threads      throughput          unit  speed-up  efficiency  best-rep speed-up  cores got  per-core eff.  of bandwidth  of FMA peak\n";
  for (const auto& k : r.kernels) {
    for (std::size_t i = 0; i < k.threads.size(); ++i) {
      std::snprintf(line, sizeof line, "%-12s  %7d  %14.4g  %12s  %7.2fx  %9.0f%%  %16.2fx  %9.2f  %12.0f%%  %11.1f%%  %10.1f%%\n",
                    i == 0 ? k.name.c_str() : "", k.threads[i], k.throughput[i], k.unit.c_str(), k.speedup[i],
                    100 * k.efficiency[i], k.speedup_best[i], k.cores_used[i], 100 * k.cpu_efficiency[i], 100 * k.bandwidth_fraction[i],
                    100 * k.arithmetic_fraction[i]);
      s += line;
    }
    std::snprintf(line, sizeof line, "              identical: %s; %s-bound estimate (%.0f bytes, %.0f flops an item); %s\n",
                  k.identical ? "yes" : "NO", k.bound.c_str(), k.bytes_per_item, k.flops_per_item, k.description.c_str());
    s += line;
    if (!k.diagnostics.empty()) {
      s += "              ";
      for (const auto& [key, value] : k.diagnostics) {
        std::snprintf(line, sizeof line, "%s %.4g  ", key.c_str(), value);
        s += line;
      }
      s += "\n";
    }
  }
  if (!r.commands.empty()) {
    s += "command      1 thread s  2 threads s  speed-up  cores got (1 / 2)  identical  workload\n";
    for (const auto& c : r.commands) {
      std::snprintf(line, sizeof line, "%-11s  %10.3f  %11.3f  %7.2fx  %8.2f / %-6.2f  %9s  %s\n", c.name.c_str(),
                    c.seconds_1, c.seconds_2, c.speedup, c.cores_1, c.cores_2, c.identical ? "yes" : "NO",
                    c.workload.c_str());
      s += line;
    }
  }
  return s;
}

std::string scalingJson(const ScalingReport& r) {
  using nlohmann::json;
  json j;
  j["protocol"] = "P4";
  j["machine"] = r.machine;
  j["hardware_threads"] = r.hardware_threads;
  j["log"] = r.log;
  j["reps"] = r.reps;
  j["load_average_before"] = r.load_before;
  j["load_average_after"] = r.load_after;
  j["timing"] = "throughput: median over the repetitions, each repetition running every thread count in turn";
  j["limits"] = {{"threads", r.limits.threads},
                 {"triad_gbps", r.limits.triad_gbps},
                 {"fma_gflops", r.limits.fma_gflops},
                 {"fma_isa", r.limits.fma_isa},
                 {"note", "best repetition; triad counts 24 bytes an element (STREAM)"}};
  json ks = json::array();
  for (const auto& k : r.kernels) {
    json d = json::object();
    for (const auto& [key, value] : k.diagnostics) d[key] = value;
    const std::size_t last = k.threads.size() - 1;
    const bool memory = k.bound == "memory";
    ks.push_back({{"name", k.name},
                  {"description", k.description},
                  {"unit", k.unit},
                  {"items_per_pass", k.items_per_pass},
                  {"threads", k.threads},
                  {"throughput", k.throughput},
                  {"throughput_reps", k.rep_throughput},
                  {"speedup", k.speedup},
                  {"efficiency", k.efficiency},
                  {"throughput_best", k.throughput_best},
                  {"speedup_best", k.speedup_best},
                  {"cores_used", k.cores_used},
                  {"cpu_efficiency", k.cpu_efficiency},
                  {"speedup_max", k.speedup_max},
                  {"identical", k.identical},
                  {"bytes_per_item", k.bytes_per_item},
                  {"flops_per_item", k.flops_per_item},
                  {"bandwidth_fraction", k.bandwidth_fraction},
                  {"arithmetic_fraction", k.arithmetic_fraction},
                  {"limit",
                   {{"kind", memory ? "memory bandwidth (triad)" : "arithmetic peak (FMA)"},
                    {"value", memory ? r.limits.triad_gbps[last] : r.limits.fma_gflops[last]},
                    {"unit", memory ? "GB/s" : "GFLOP/s"},
                    {"threads", k.threads[last]},
                    {"fraction", memory ? k.bandwidth_fraction[last] : k.arithmetic_fraction[last]}}},
                  {"diagnostics", d}});
  }
  j["kernels"] = ks;
  json cs = json::array();
  for (const auto& c : r.commands)
    cs.push_back({{"name", c.name},
                  {"workload", c.workload},
                  {"seconds_1_thread", c.seconds_1},
                  {"seconds_2_threads", c.seconds_2},
                  {"speedup", c.speedup},
                  {"cores_used_1_thread", c.cores_1},
                  {"cores_used_2_threads", c.cores_2},
                  {"identical", c.identical}});
  j["commands"] = cs;
  return j.dump(2) + "\n";
}

void writeScalingPng(const ScalingReport& r, const std::string& path) {
  const int W = 720, H = 520, left = 70, right = 190, top = 50, bottom = 60;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  int n = 1;
  double top_speedup = 0;
  for (const auto& k : r.kernels) {
    n = std::max(n, k.threads.empty() ? 1 : k.threads.back());
    top_speedup = std::max(top_speedup, k.speedup_max);
  }
  const double xmax = std::max(2, n);
  const double ymax = std::ceil(std::max(xmax + 0.5, std::min(2.0 * xmax, top_speedup + 0.25)) * 2) / 2;
  const double ystep = ymax <= 4 ? 0.5 : std::ceil(ymax / 8);
  auto at = [&](double t, double s) {
    return cv::Point(static_cast<int>(left + (t - 1) / (xmax - 1) * (W - left - right)),
                     static_cast<int>(H - bottom - s / ymax * (H - top - bottom)));
  };
  const cv::Scalar black(0, 0, 0), grey(170, 170, 170);
  cv::line(img, at(1, 0), at(xmax, 0), black, 1, cv::LINE_AA);
  cv::line(img, at(1, 0), at(1, ymax), black, 1, cv::LINE_AA);
  for (int t = 1; t <= static_cast<int>(xmax); ++t) {
    cv::line(img, at(t, 0), at(t, 0) + cv::Point(0, 5), black);
    cv::putText(img, std::to_string(t), at(t, 0) + cv::Point(-5, 22), cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1, cv::LINE_AA);
  }
  for (double s = 0; s <= ymax + 1e-9; s += ystep) {
    cv::line(img, at(1, s), at(xmax, s), cv::Scalar(235, 235, 235), 1);
    cv::line(img, at(1, s), at(1, s) - cv::Point(5, 0), black);
    char tick[16];
    std::snprintf(tick, sizeof tick, "%g", s);
    cv::putText(img, tick, at(1, s) - cv::Point(40, -5), cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1, cv::LINE_AA);
  }
  // The ideal line, dashed.
  for (double t = 1; t < xmax; t += 0.1) cv::line(img, at(t, t), at(std::min(xmax, t + 0.05), std::min(xmax, t + 0.05)), grey, 2, cv::LINE_AA);
  cv::putText(img, "threads", cv::Point((W - right + left) / 2 - 30, H - 15), cv::FONT_HERSHEY_SIMPLEX, 0.55, black, 1, cv::LINE_AA);
  cv::putText(img, "speed-up", cv::Point(8, top - 22), cv::FONT_HERSHEY_SIMPLEX, 0.55, black, 1, cv::LINE_AA);
  cv::putText(img, "P4 thread scaling (" + std::to_string(r.hardware_threads) + " hardware threads)", cv::Point(left + 110, top - 22),
              cv::FONT_HERSHEY_SIMPLEX, 0.55, black, 1, cv::LINE_AA);
  const cv::Scalar colours[] = {{180, 90, 30}, {40, 40, 200}, {40, 150, 40}, {160, 40, 160}, {0, 140, 230}};
  int row = 0;
  for (const auto& k : r.kernels) {
    const cv::Scalar c = colours[row % 5];
    for (std::size_t i = 0; i < k.threads.size(); ++i) {
      const cv::Point p = at(k.threads[i], std::min(ymax, k.speedup[i]));
      cv::circle(img, p, 4, c, cv::FILLED, cv::LINE_AA);
      if (i > 0) cv::line(img, at(k.threads[i - 1], std::min(ymax, k.speedup[i - 1])), p, c, 2, cv::LINE_AA);
    }
    const cv::Point legend(W - right + 15, top + 20 + 24 * row);
    cv::line(img, legend, legend + cv::Point(20, 0), c, 2, cv::LINE_AA);
    char label[64];
    std::snprintf(label, sizeof label, "%s %.2fx%s", k.name.c_str(), k.speedup.empty() ? 0.0 : k.speedup.back(),
                  k.identical ? "" : " (!=)");
    cv::putText(img, label, legend + cv::Point(26, 5), cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1, cv::LINE_AA);
    ++row;
  }
  const cv::Point legend(W - right + 15, top + 20 + 24 * row);
  cv::line(img, legend, legend + cv::Point(20, 0), grey, 2, cv::LINE_AA);
  cv::putText(img, "ideal", legend + cv::Point(26, 5), cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1, cv::LINE_AA);
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", img, png)) throw IoError(path + ": could not encode the PNG");
  writeFileAtomically(path, std::string(png.begin(), png.end()));
}

}  // namespace selfloc::bench
