#pragma once
// Protocol P1 of ../shared/BENCHMARK.md ("pairs-1m"): integrate the partial map of scan j onto that of
// scan i for every pair of scans about 1 m apart, and score against the reference poses.
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "engine/matching/matcher.h"
#include "sensors/laser/carmen_log.h"
#include "sensors/laser/segment_extraction.h"

namespace selfloc {

enum class PriorKind { None, Noisy };
PriorKind parsePriorKind(const std::string& s);  // "none" | "noisy"
std::string priorKindName(PriorKind p);

struct PairsOptions {
  PriorKind prior = PriorKind::None;
  double spacing = 1.0;        // metres between the reference positions of i and j
  std::size_t max_gap = 50;    // j - i at most this
  std::string method = "default";  // a matcher method ("all", "successive+perpendicular", ...),
                                   // "default", or the peer "pcl-icp"
  int threads = 0;  // 0: all cores
  unsigned prior_seed = 42;    // std::mt19937 seed of the noisy prior (BENCHMARK.md)
  double prior_max_translation = 0.3;  // metres: the noisy prior's U[-a, a] on x and y
  double prior_max_rotation_deg = 10;  // degrees: its U[-a, a] on theta
  double correct_translation = 0.15;   // metres
  double correct_rotation_deg = 3.0;   // degrees
  laser::SegmentExtractionOptions extraction;
  MatcherOptions matcher;      // method and threads are set from the fields above
  std::size_t limit = 0;       // evaluate only the first `limit` pairs (0: all)
};

// The matcher configuration `selfloc pairs --method default` uses (chosen by measurement on the shared
// logs; see README).
Method defaultMethod();

struct PairOutcome {
  std::size_t i = 0, j = 0;
  Pose2 truth;      // T_ij from the reference poses
  Pose2 initial;    // the prior given to the method (identity for prior none)
  Pose2 estimate;
  PoseError error;
  bool correct = false;
  double ms = 0.0;  // segment extraction of both scans + matching
  double measure = 0.0;
  std::size_t candidates = 0;
};

struct PairsSummary {
  std::size_t pairs = 0;
  double correct_rate = 0.0;              // fraction in [0, 1]
  double median_trans_err_m = 0.0, median_rot_err_deg = 0.0;
  double median_trans_err_correct_m = 0.0, median_rot_err_correct_deg = 0.0;
  double mean_ms = 0.0, median_ms = 0.0;
  double mean_candidates = 0.0;
};

struct PairsReport {
  std::string dataset;
  std::string prior;
  std::string method;
  int threads = 1;  // the worker threads the matcher used
  std::vector<PairOutcome> outcomes;
  PairsSummary summary;
};

// The P1 pairs of a log: for each i, the first later j whose reference position is >= spacing away,
// if j - i <= max_gap.
std::vector<std::pair<std::size_t, std::size_t>> pairsOf(const laser::CarmenLog& log, double spacing,
                                                         std::size_t max_gap);

// Runs P1. `progress(done, total)` is called after each pair when given.
PairsReport runPairs(const laser::CarmenLog& log, const PairsOptions& options,
                     const std::function<void(std::size_t, std::size_t)>& progress = {});

PairsSummary summarize(const std::vector<PairOutcome>& outcomes);

std::string pairsJson(const PairsReport& report);
std::string pairsTable(const PairsReport& report);

// Median of a list (mean of the two middle values when even; 0 for an empty list).
double median(std::vector<double> v);

}  // namespace selfloc
