#include "robot/protocols/pairs_protocol.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <numeric>
#include <random>

#include "engine/error.h"
#include "robot/io/report_json.h"
#ifdef SELFLOC_HAVE_PCL_ICP
#include "sensors/laser/pcl_icp.h"
#endif

namespace selfloc {

PriorKind parsePriorKind(const std::string& s) {
  if (s == "none") return PriorKind::None;
  if (s == "noisy") return PriorKind::Noisy;
  throw InvalidArgument("unknown prior '" + s + "' (expected none or noisy)");
}

std::string priorKindName(PriorKind p) { return p == PriorKind::None ? "none" : "noisy"; }

Method defaultMethod() { return Method::parse("all"); }

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const std::size_t n = v.size(), h = n / 2;
  std::nth_element(v.begin(), v.begin() + h, v.end());
  if (n % 2 == 1) return v[h];
  const double hi = v[h];
  const double lo = *std::max_element(v.begin(), v.begin() + h);
  return 0.5 * (lo + hi);
}

std::vector<std::pair<std::size_t, std::size_t>> pairsOf(const laser::CarmenLog& log, double spacing,
                                                         std::size_t max_gap) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  const auto& s = log.scans;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size() && j - i <= max_gap; ++j)
      if (std::hypot(s[j].pose.x - s[i].pose.x, s[j].pose.y - s[i].pose.y) >= spacing) {
        out.emplace_back(i, j);
        break;
      }
  return out;
}

PairsReport runPairs(const laser::CarmenLog& log, const PairsOptions& options,
                     const std::function<void(std::size_t, std::size_t)>& progress) {
  PairsReport report;
  report.dataset = std::filesystem::path(log.path).filename().string();
  for (const char* suffix : {".gz", ".log"})
    if (report.dataset.size() > std::strlen(suffix) &&
        report.dataset.ends_with(suffix))
      report.dataset.resize(report.dataset.size() - std::strlen(suffix));
  report.prior = priorKindName(options.prior);

  const bool icp = options.method == "pcl-icp";
#ifndef SELFLOC_HAVE_PCL_ICP
  if (icp) throw InvalidArgument("this build has no PCL ICP peer (configure with SELFLOC_WITH_PCL=ON)");
#endif
  MatcherOptions mo = options.matcher;
  if (!icp) mo.method = options.method == "default" ? defaultMethod() : Method::parse(options.method);
  mo.threads = options.threads;
  const Matcher matcher(mo);
  report.threads = matcher.threads();
  report.method = icp ? "pcl-icp" : mo.method.name();

  auto pairs = pairsOf(log, options.spacing, options.max_gap);
  if (options.limit > 0 && pairs.size() > options.limit) pairs.resize(options.limit);

  // The noisy prior is drawn in pair order from one generator, dx then dy then dtheta (BENCHMARK.md).
  std::mt19937 rng(options.prior_seed);
  std::uniform_real_distribution<double> ut(-options.prior_max_translation, options.prior_max_translation);
  const double ra = degToRad(options.prior_max_rotation_deg);
  std::uniform_real_distribution<double> ur(-ra, ra);

#ifdef SELFLOC_HAVE_PCL_ICP
  // The PCL ICP peer is tuned per prior (gates in metres, coarse to fine, each stage started from the
  // last): with the noisy prior a few small gates suffice, while without one the scans start up to a
  // metre apart and turned, so the first gates must reach that far (docs/tuning-notes.md).
  laser::PclIcpOptions icp_options;  // noisy: the defaults
  if (options.prior == PriorKind::None)
    icp_options.stages = {{10.0, 50}, {3.0, 50}, {1.0, 50}, {0.5, 50}, {0.25, 50}, {0.1, 50}};
#endif

  using Clock = std::chrono::steady_clock;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const auto [i, j] = pairs[k];
    PairOutcome o;
    o.i = i, o.j = j;
    o.truth = relativePose(log.scans[i].pose, log.scans[j].pose);
    if (options.prior == PriorKind::Noisy) {
      const double dx = ut(rng), dy = ut(rng), dth = ur(rng);
      o.initial = o.truth * Pose2(dx, dy, dth);
    }
    const auto t0 = Clock::now();
    if (icp) {
#ifdef SELFLOC_HAVE_PCL_ICP
      const auto r = laser::pclIcpAlign(log.scans[i].scan.validPoints(), log.scans[j].scan.validPoints(),
                                        o.initial, icp_options);
      o.estimate = r.T_1_2;
      o.measure = r.fitness;
#endif
    } else {
      const PartialMap m1 = laser::extractPartialMap(log.scans[i].scan, options.extraction);
      const PartialMap m2 = laser::extractPartialMap(log.scans[j].scan, options.extraction);
      std::optional<Prior> prior;
      if (options.prior == PriorKind::Noisy) prior = Prior{o.initial};
      const MatchResult r = matcher.match(m1, m2, prior);
      o.estimate = r.T_1_2;
      o.measure = r.measure;
      o.candidates = r.candidates_evaluated;
    }
    o.ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    o.error = poseError(o.truth, o.estimate);
    o.correct = o.error.trans < options.correct_translation &&
                o.error.rot < degToRad(options.correct_rotation_deg);
    report.outcomes.push_back(o);
    if (progress) progress(k + 1, pairs.size());
  }
  report.summary = summarize(report.outcomes);
  return report;
}

PairsSummary summarize(const std::vector<PairOutcome>& outcomes) {
  PairsSummary s;
  s.pairs = outcomes.size();
  if (outcomes.empty()) return s;
  std::vector<double> te, re, tec, rec, ms;
  double cand = 0;
  for (const auto& o : outcomes) {
    te.push_back(o.error.trans);
    re.push_back(radToDeg(o.error.rot));
    ms.push_back(o.ms);
    cand += static_cast<double>(o.candidates);
    if (o.correct) tec.push_back(o.error.trans), rec.push_back(radToDeg(o.error.rot));
  }
  s.correct_rate = static_cast<double>(tec.size()) / static_cast<double>(outcomes.size());
  s.median_trans_err_m = median(te);
  s.median_rot_err_deg = median(re);
  s.median_trans_err_correct_m = median(tec);
  s.median_rot_err_correct_deg = median(rec);
  s.mean_ms = std::accumulate(ms.begin(), ms.end(), 0.0) / static_cast<double>(ms.size());
  s.median_ms = median(ms);
  s.mean_candidates = cand / static_cast<double>(outcomes.size());
  return s;
}

std::string pairsJson(const PairsReport& r) {
  const auto& s = r.summary;
  Json j;
  j["protocol"] = "P1 pairs-1m";
  j["dataset"] = r.dataset;
  j["prior"] = r.prior;
  j["method"] = r.method;
  j["threads"] = r.threads;
  j["pairs"] = s.pairs;
  j["correct_rate"] = reportNumber(s.correct_rate);
  j["median_trans_err_m"] = reportNumber(s.median_trans_err_m);
  j["median_rot_err_deg"] = reportNumber(s.median_rot_err_deg);
  j["median_trans_err_correct_m"] = reportNumber(s.median_trans_err_correct_m);
  j["median_rot_err_correct_deg"] = reportNumber(s.median_rot_err_correct_deg);
  j["mean_ms"] = reportNumber(s.mean_ms);
  j["median_ms"] = reportNumber(s.median_ms);
  j["mean_candidates"] = reportNumber(s.mean_candidates);
  Json& pairs = j["per_pair"] = Json::array();
  for (const auto& o : r.outcomes) {
    Json p;
    p["i"] = o.i;
    p["j"] = o.j;
    p["trans_err_m"] = reportNumber(o.error.trans);
    p["rot_err_deg"] = reportNumber(radToDeg(o.error.rot));
    p["correct"] = o.correct;
    p["ms"] = reportNumber(o.ms);
    p["measure"] = reportNumber(o.measure);
    p["candidates"] = o.candidates;
    pairs.push_back(std::move(p));
  }
  return reportText(j);
}

std::string pairsTable(const PairsReport& r) {
  const auto& s = r.summary;
  return fmt::format(
      "| dataset | prior | method | threads | pairs | correct % | median err (cm / deg) | "
      "median err correct (cm / deg) | mean ms | median ms |\n"
      "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n"
      "| {} | {} | {} | {} | {} | {:.1f} | {:.1f} / {:.2f} | {:.1f} / {:.2f} | {:.2f} | {:.2f} |\n",
      r.dataset, r.prior, r.method, r.threads, s.pairs,
      100.0 * s.correct_rate, 100.0 * s.median_trans_err_m, s.median_rot_err_deg,
      100.0 * s.median_trans_err_correct_m, s.median_rot_err_correct_deg, s.mean_ms,
      s.median_ms);
}

}  // namespace selfloc
