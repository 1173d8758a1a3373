#include "robot/protocols/relocalize_protocol.h"

#include <chrono>
#include <filesystem>
#include <fmt/format.h>
#include <numeric>

#include "engine/error.h"
#include "engine/mapping/segment_map.h"
#include "engine/grid/vectorize.h"
#include "robot/io/report_json.h"
#include "robot/protocols/pairs_protocol.h"

namespace selfloc {

MapSource parseMapSource(const std::string& s) {
  if (s == "segments") return MapSource::Segments;
  if (s == "grid") return MapSource::Grid;
  throw InvalidArgument("unknown map source '" + s + "' (segments or grid)");
}

std::string mapSourceName(MapSource m) { return m == MapSource::Segments ? "segments" : "grid"; }

LocalizerDecision parseDecision(const std::string& s) {
  if (s == "likelihood") return LocalizerDecision::Likelihood;
  if (s == "eq12") return LocalizerDecision::SegmentVote;
  throw InvalidArgument("unknown decision '" + s + "' (likelihood or eq12)");
}

std::string decisionName(LocalizerDecision d) {
  return d == LocalizerDecision::Likelihood ? "likelihood" : "eq12";
}

CompleteMap buildCompleteMap(const laser::CarmenLog& log,
                             const laser::SegmentExtractionOptions& extraction, MapSource source) {
  CompleteMap map;
  for (std::size_t i = 0; i < log.scans.size(); i += 2) {
    const Pose2& g = log.scans[i].pose;
    const PartialMap m = laser::extractPartialMap(log.scans[i].scan, extraction);
    for (const Segment& s : m.segments) map.raw_segments.push_back(s.transformed(g));
    const FreeSpace& f = m.free_space;
    map.grid.addScan(g * f.sensor, f.angle_min, f.angle_increment, f.range);
  }
  map.segments = source == MapSource::Segments ? mergeSegments(map.raw_segments)
                                               : vectorizeGrid(occupancyOf(map.grid));
  return map;
}

PartialMap queryMap(const laser::CarmenLog& log, std::size_t i, std::size_t scans_per_query,
                    const laser::SegmentExtractionOptions& extraction) {
  if (i >= log.scans.size()) throw InvalidArgument("query scan " + std::to_string(i) + " not in the log");
  PartialMap q = laser::extractPartialMap(log.scans[i].scan, extraction);
  for (std::size_t k = 1; k < scans_per_query && 2 * k <= i; ++k) {
    const std::size_t j = i - 2 * k;
    const Pose2 T_ij = relativePose(log.scans[i].pose, log.scans[j].pose);
    for (const Segment& s : laser::extractPartialMap(log.scans[j].scan, extraction).segments)
      q.segments.push_back(s.transformed(T_ij));
  }
  return q;
}

RelocalizeReport runRelocalize(const laser::CarmenLog& log, const RelocalizeOptions& options,
                               const std::function<void(std::size_t, std::size_t)>& progress) {
  if (options.scans_per_query < 1) throw InvalidArgument("scans per query must be >= 1");
  if (options.query_modulo < 1 || options.query_residue >= options.query_modulo)
    throw InvalidArgument("query residue must be below the modulo");
  using Clock = std::chrono::steady_clock;
  RelocalizeReport report;
  report.dataset = std::filesystem::path(log.path).filename().string();
  report.scans_per_query = options.scans_per_query;

  const auto t_map = Clock::now();
  CompleteMap map = buildCompleteMap(log, options.extraction, options.map);
  report.map = mapSourceName(options.map);
  report.decide = decisionName(options.localizer.decide);
  report.map_raw_segments = map.raw_segments.size();
  report.map_segments = map.segments.size();
  report.map_cells = static_cast<std::size_t>(map.grid.width() * map.grid.height());
  LocalizerOptions lo = options.localizer;
  lo.threads = options.threads;
  const VotingLocalizer localizer(std::move(map.segments), lo);
  report.threads = localizer.threads();
  report.map_corners = localizer.mapCorners().size();
  report.map_seconds = std::chrono::duration<double>(Clock::now() - t_map).count();

  std::vector<std::size_t> queries;
  for (std::size_t i = options.query_residue; i < log.scans.size(); i += options.query_modulo)
    queries.push_back(i);
  if (options.limit > 0 && queries.size() > options.limit) queries.resize(options.limit);

  for (std::size_t k = 0; k < queries.size(); ++k) {
    const std::size_t i = queries[k];
    QueryOutcome o;
    o.scan = i;
    o.truth = log.scans[i].pose;
    const auto t0 = Clock::now();
    const PartialMap q = queryMap(log, i, options.scans_per_query, options.extraction);
    LocalizationResult r;
    if (!q.segments.empty()) r = localizer.localize(q);
    o.ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    o.found = r.found;
    o.estimate = r.pose;
    o.score = r.score;
    o.runner_up_score = r.runner_up_score;
    o.confidence = r.confidence;
    o.hypotheses = r.hypotheses;
    o.error = poseError(o.truth, o.estimate);
    o.correct = o.found && o.error.trans < options.correct_translation &&
                o.error.rot < degToRad(options.correct_rotation_deg);
    report.outcomes.push_back(o);
    if (progress) progress(k + 1, queries.size());
  }
  report.summary = summarize(report.outcomes);
  return report;
}

RelocalizeSummary summarize(const std::vector<QueryOutcome>& outcomes) {
  RelocalizeSummary s;
  s.queries = outcomes.size();
  if (outcomes.empty()) return s;
  std::vector<double> te, re, ms;
  std::size_t correct = 0;
  double hyps = 0;
  for (const auto& o : outcomes) {
    te.push_back(o.error.trans);
    re.push_back(radToDeg(o.error.rot));
    ms.push_back(o.ms);
    hyps += static_cast<double>(o.hypotheses);
    correct += o.correct;
  }
  const double n = static_cast<double>(outcomes.size());
  s.correct_rate = static_cast<double>(correct) / n;
  s.median_trans_err_m = median(te);
  s.median_rot_err_deg = median(re);
  s.mean_ms = std::accumulate(ms.begin(), ms.end(), 0.0) / n;
  s.median_ms = median(ms);
  s.mean_hypotheses = hyps / n;
  return s;
}

std::string relocalizeJson(const RelocalizeReport& r) {
  const auto& s = r.summary;
  Json j;
  j["protocol"] = "P2 relocalize";
  j["dataset"] = r.dataset;
  j["map"] = r.map;
  j["decide"] = r.decide;
  j["queries"] = s.queries;
  j["scans_per_query"] = r.scans_per_query;
  j["threads"] = r.threads;
  j["correct_rate"] = reportNumber(s.correct_rate);
  j["median_trans_err_m"] = reportNumber(s.median_trans_err_m);
  j["median_rot_err_deg"] = reportNumber(s.median_rot_err_deg);
  j["mean_ms"] = reportNumber(s.mean_ms);
  j["median_ms"] = reportNumber(s.median_ms);
  j["mean_hypotheses"] = reportNumber(s.mean_hypotheses);
  j["map_cells"] = r.map_cells;
  j["map_raw_segments"] = r.map_raw_segments;
  j["map_segments"] = r.map_segments;
  j["map_corners"] = r.map_corners;
  j["map_seconds"] = reportNumber(r.map_seconds);
  Json& queries = j["per_query"] = Json::array();
  for (const auto& o : r.outcomes) {
    Json q;
    q["scan"] = o.scan;
    q["found"] = o.found;
    q["correct"] = o.correct;
    q["trans_err_m"] = reportNumber(o.error.trans);
    q["rot_err_deg"] = reportNumber(radToDeg(o.error.rot));
    q["ms"] = reportNumber(o.ms);
    q["score"] = reportNumber(o.score);
    q["runner_up_score"] = reportNumber(o.runner_up_score);
    q["confidence"] = reportNumber(o.confidence);
    q["hypotheses"] = o.hypotheses;
    queries.push_back(std::move(q));
  }
  return reportText(j);
}

std::string relocalizeTable(const RelocalizeReport& r) {
  const auto& s = r.summary;
  return fmt::format(
      "| dataset | map | scans/query | threads | queries | correct % | median err (cm / deg) | mean ms | "
      "median ms | map segments (raw) | map corners | map cells |\n"
      "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n"
      "| {} | {} | {} | {} | {} | {:.1f} | {:.1f} / {:.2f} | {:.2f} | {:.2f} | {} ({}) | {} | {} |\n",
      r.dataset, r.map, r.scans_per_query, r.threads, s.queries, 100.0 * s.correct_rate,
      100.0 * s.median_trans_err_m, s.median_rot_err_deg, s.mean_ms, s.median_ms, r.map_segments,
      r.map_raw_segments, r.map_corners, r.map_cells);
}

}  // namespace selfloc
