// The `selfloc` command: one subcommand per job (see `selfloc --help`).
#include <chrono>
#include <cmath>
#include <optional>
#include <cstdio>
#include <memory>
#include <cstdint>
#include <cstring>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "engine/matching/matcher.h"
#include "robot/io/atomic_file.h"
#include "robot/cli/cli_args.h"
#include "robot/cli/bench_command.h"
#include "robot/cli/command_group.h"
#include "robot/config/configuration.h"
#include "robot/protocols/integration_outputs.h"
#include "robot/io/report_json.h"
#include "robot/io/map_io.h"
#include "robot/protocols/pairs_protocol.h"
#include "robot/cli/progress.h"
#include "robot/protocols/relations.h"
#include "robot/protocols/relocalize_protocol.h"
#include "robot/io/segment_map_io.h"
#include "engine/grid/occupancy_grid.h"
#include "engine/grid/vectorize.h"
#include "engine/localization/voting_localizer.h"
#include "robot/io/svg.h"
#include "robot/io/trajectory.h"
#include "robot/cli/plan_command.h"
#include "robot/cli/coop_command.h"
#include "robot/cli/floorcam_command.h"
#include "robot/cli/omni_command.h"
#include "robot/cli/replay_command.h"
#include "robot/cli/serve_command.h"
#include "sensors/laser/carmen_log.h"
#include "sensors/laser/segment_extraction.h"
#include "sensors/sim/laser_sim.h"

namespace selfloc {
namespace {

using cli::Args;
using cli::CommandSpec;

const cli::OptionSpec kSkipBad{"skip-bad-lines", "", "skip malformed log lines (and say how many) instead of failing", ""};
const cli::OptionSpec kThreads{"threads", "N",
                               "worker threads of every engine object (0: all cores; default: the configuration's "
                               "threads, 0)",
                               ""};
const cli::OptionSpec kConfig{"config", "FILE",
                              "YAML configuration overriding the defaults (robot/config/defaults.yaml lists every "
                              "key); the options given here override it",
                              ""};
const cli::OptionSpec kMethod{"method", "NAME",
                              "transformation generators: successive, random, perpendicular, all, "
                              "a '+'-joined union of them, or default (default: the configuration's, all)",
                              ""};

laser::CarmenLog readLog(const Args& a, const std::string& path) {
  laser::ReadOptions ro;
  ro.skip_bad_lines = a.flag("skip-bad-lines");
  laser::CarmenLog log = laser::readCarmenLog(path, ro);
  if (log.skipped_lines > 0)
    std::fprintf(stderr, "selfloc: warning: skipped %zu malformed line(s) of %s (first: %s)\n",
                 log.skipped_lines, path.c_str(),
                 log.skipped_messages.empty() ? "?" : log.skipped_messages.front().c_str());
  return log;
}

// A whole-number option within [lo, hi]. Checked before any narrowing cast, so that e.g. --rays -1 or
// --threads 4294967297 is an error rather than a huge or wrapped value.
long intOption(const Args& a, const std::string& name, long lo, long hi) {
  const long v = a.getInt(name);
  if (v < lo || v > hi)
    throw InvalidArgument("--" + name + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                          "], got " + std::to_string(v));
  return v;
}

std::size_t scanIndex(const laser::CarmenLog& log, const std::string& text, const std::string& what) {
  const long k = cli::parseInt(text, what);
  if (k < 0 || static_cast<std::size_t>(k) >= log.scans.size())
    throw InvalidArgument(what + " = " + text + " is out of range: " + log.path + " has " +
                          std::to_string(log.scans.size()) + " scans (0.." +
                          std::to_string(log.scans.size() - 1) + ")");
  return static_cast<std::size_t>(k);
}

// The configuration of a run: --config FILE over the defaults, then --threads (the one thread setting,
// handed to every engine object the command makes).
config::Configuration configuration(const Args& a) {
  config::Configuration c = a.maybe("config") ? config::loadConfiguration(*a.maybe("config"))
                                              : config::defaultConfiguration();
  if (a.maybe("threads")) c.threads = static_cast<int>(intOption(a, "threads", 0, 4096));
  c.matcher.threads = c.threads;
  c.localizer.threads = c.threads;
  c.integrate.threads = c.threads;
  setMaxCells(static_cast<std::size_t>(c.max_cells));
  return c;
}

// --json FILE, checked before the computation rather than after it.
void checkJsonTarget(const Args& a) {
  if (const auto path = a.maybe("json")) checkOutputFile(*path, "--json");
}

// The resolved configuration beside a report: FILE.json -> FILE.config.yaml.
void writeConfigBeside(const std::string& json_path, const config::Configuration& c) {
  const std::string stem = json_path.size() > 5 && json_path.substr(json_path.size() - 5) == ".json"
                               ? json_path.substr(0, json_path.size() - 5)
                               : json_path;
  writeFileAtomically(stem + ".config.yaml", config::configurationYaml(c));
}

MatcherOptions matcherOptions(const Args& a, const config::Configuration& c) {
  MatcherOptions o = c.matcher;
  if (const auto m = a.maybe("method")) o.method = *m == "default" ? defaultMethod() : Method::parse(*m);
  return o;
}

// ---- match ----
const CommandSpec kMatchSpec{
    "match", "LOG I J", "Integrates the partial map of scan J onto that of scan I (paper section 4).",
    {"LOG", "I", "J"},
    {kMethod, kThreads, kConfig, {"svg", "FILE", "draw scan I's segments and scan J's moved onto them (SVG)", ""}, kSkipBad},
    "Prints T_IJ (the pose of scan J in the frame of scan I) as x y theta, its measure (metres of\n"
    "scan I's segments matched), the number of candidates evaluated and the time. When the log\n"
    "carries reference poses, the error against them is printed too."};

int runMatch(const Args& a) {
  const auto log = readLog(a, a.positional(0));
  const std::size_t i = scanIndex(log, a.positional(1), "I"), j = scanIndex(log, a.positional(2), "J");
  const config::Configuration cfg = configuration(a);
  const Matcher matcher(matcherOptions(a, cfg));
  const auto t0 = std::chrono::steady_clock::now();
  const PartialMap m1 = laser::extractPartialMap(log.scans[i].scan, cfg.extraction);
  const PartialMap m2 = laser::extractPartialMap(log.scans[j].scan, cfg.extraction);
  const MatchResult r = matcher.match(m1, m2);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const Pose2 truth = relativePose(log.scans[i].pose, log.scans[j].pose);
  const PoseError e = poseError(truth, r.T_1_2);
  std::printf("transform   x=%.4f m  y=%.4f m  theta=%.3f deg%s\n", r.T_1_2.x, r.T_1_2.y,
              radToDeg(r.T_1_2.theta), r.found ? "" : "  (no match found)");
  std::printf("measure     %.3f m matched (%.0f%% of the shorter map)\n", r.measure, 100 * r.measure_fraction);
  std::printf("candidates  %zu evaluated, %zu refined; corners %zu / %zu; segments %zu / %zu\n",
              r.candidates_evaluated, r.candidates_refined, r.corners1, r.corners2, m1.segments.size(),
              m2.segments.size());
  std::printf("time        %.3f ms (segment extraction included), %d thread(s)\n", ms, matcher.threads());
  std::printf("reference   x=%.4f m  y=%.4f m  theta=%.3f deg  error %.3f m / %.3f deg\n", truth.x,
              truth.y, radToDeg(truth.theta), e.trans, radToDeg(e.rot));
  if (const auto path = a.maybe("svg")) {
    SvgPicture pic;
    pic.segments(m1.segments, "#2471a3", 0.05);
    std::vector<Segment> moved;
    for (const auto& s : m2.segments) moved.push_back(s.transformed(r.T_1_2));
    pic.segments(moved, "#c0392b", 0.03);
    pic.pose(Pose2(), "#2471a3");
    pic.pose(r.T_1_2, "#c0392b");
    writeFileAtomically(*path, pic.str());
    std::printf("wrote %s (blue: scan %zu, red: scan %zu moved by the transform)\n", path->c_str(), i, j);
  }
  return 0;
}

// ---- segments ----
const CommandSpec kSegmentsSpec{
    "segments", "LOG I", "Extracts the segments of scan I and draws them over the scan's points.",
    {"LOG", "I"},
    {{"svg", "FILE", "write the picture to FILE (SVG)", ""}, kConfig, kSkipBad},
    "Prints one line per segment: first and last ray, end points (metres, robot frame), length, RMS."};

int runSegments(const Args& a) {
  const auto log = readLog(a, a.positional(0));
  const std::size_t i = scanIndex(log, a.positional(1), "I");
  const auto& scan = log.scans[i].scan;
  const auto segs = laser::extractScanSegments(scan, configuration(a).extraction);
  std::printf("scan %zu: %zu rays, %zu segments\n", i, scan.size(), segs.size());
  for (const auto& s : segs)
    std::printf("  rays %3zu-%3zu  (%7.3f, %7.3f) -> (%7.3f, %7.3f)  %.2f m  rms %.3f m\n", s.first_ray,
                s.last_ray, s.segment.a.x(), s.segment.a.y(), s.segment.b.x(), s.segment.b.y(),
                s.segment.length(), s.rms);
  if (const auto path = a.maybe("svg")) {
    SvgPicture pic;
    const std::vector<Vec2> pts = scan.validPoints();
    std::vector<Segment> lines;
    for (const auto& s : segs) lines.push_back(s.segment);
    pic.points(pts, "#888");
    pic.segments(lines, "#c0392b");
    pic.pose(Pose2(), "#2471a3");
    writeFileAtomically(*path, pic.str());
    std::printf("wrote %s\n", path->c_str());
  }
  return 0;
}

// ---- pairs ----
const CommandSpec kPairsSpec{
    "pairs", "LOG",
    "Protocol P1 (pairs-1m) of BENCHMARK.md: integrates scan j onto scan i for every pair about 1 m\n"
    "apart and scores the result against the log's reference poses.",
    {"LOG"},
    {{"prior", "none|noisy", "initial guess: identity (none) or truth perturbed by U[-0.3,0.3] m, U[-10,10] deg", "none"},
     {"spacing", "METRES", "distance between the reference positions of i and j", "1.0"},
     kMethod,
     kThreads,
     kConfig,
     {"json", "FILE", "also write the figures (and every pair) as JSON (and the configuration beside it)", ""},
     {"limit", "N", "only the first N pairs (0: all)", "0"},
     kSkipBad},
    "Methods: the paper's generators (successive, random, perpendicular, all), unions such as\n"
    "successive+perpendicular, default (the best on the shared logs), or the peer pcl-icp (PCL's\n"
    "IterativeClosestPoint on the raw points, 2-D). A pair is correct when the error is < 0.15 m\n"
    "and < 3 deg. Times include the segment extraction of both scans, not the parsing."};

int runPairsCommand(const Args& a) {
  checkJsonTarget(a);
  const auto log = readLog(a, a.positional(0));
  const config::Configuration cfg = configuration(a);
  PairsOptions o;
  o.matcher = cfg.matcher;
  o.extraction = cfg.extraction;
  o.prior = parsePriorKind(a.get("prior"));
  o.spacing = a.getDouble("spacing");
  if (!(o.spacing > 0)) throw InvalidArgument("--spacing must be > 0");
  o.method = a.maybe("method").value_or(cfg.matcher.method.name());
  o.threads = cfg.threads;
  const long limit = a.getInt("limit");
  if (limit < 0) throw InvalidArgument("--limit must be >= 0");
  o.limit = static_cast<std::size_t>(limit);
  std::unique_ptr<ProgressBar> progress;
  const PairsReport r = runPairs(log, o, [&](std::size_t done, std::size_t total) {
    if (!progress) progress = std::make_unique<ProgressBar>("pairs", total);
    progress->update(done);
  });
  progress.reset();
  if (r.outcomes.empty())
    throw InvalidArgument(log.path + ": no P1 pair to score (no scan has a later one at least --spacing " +
                          a.get("spacing") + " m away by the reference poses, within the gap limit)");
  std::cout << pairsTable(r);
  if (const auto path = a.maybe("json")) {
    writeFileAtomically(*path, pairsJson(r));
    writeConfigBeside(*path, cfg);
    std::printf("wrote %s\n", path->c_str());
  }
  return 0;
}

// ---- localize ----
const cli::OptionSpec kDecide{"decide", "likelihood|eq12",
                         "what picks the answer: the map's likelihood field, or the paper's vote (eq. 12) "
                         "(default: the configuration's, likelihood)",
                         ""};

const CommandSpec kLocalizeSpec{
    "localize", "MAP LOG I",
    "Localizes scan I of a log in a complete map with no prior, by hypothesis voting (paper\n"
    "section 2.4).",
    {"MAP", "LOG", "I"},
    {{"with", "J,K,..", "more scans of the log placed around scan I (by their odometry, or --place)", ""},
     {"place", "odom|reference", "how the --with scans are placed relative to scan I", "odom"},
     kDecide,
     kThreads,
     kConfig,
     {"svg", "FILE", "draw the map and the partial map at the pose found (SVG)", ""},
     {"json", "FILE", "also write the result as JSON", ""},
     kSkipBad},
    "MAP is a ROS map_server YAML (its PGM is vectorized into wall segments, free side on the left)\n"
    "or a segment map (`# selfloc segment map v1`, e.g. segments.txt of `selfloc integrate`).\n"
    "Prints the pose of scan I's robot in the map frame, the score (fraction of the partial map's\n"
    "length lying on the map's walls), the runner-up (the best distinct answer) and the confidence\n"
    "1 - runner_up / score: near 0 when two places explain the scan equally (a symmetric room)."};

std::vector<Segment> readMapSegments(const std::string& path, const VectorizeOptions& vectorize) {
  const std::string ext = path.size() >= 5 ? path.substr(path.size() - 5) : "";
  if (ext == ".yaml" || (path.size() >= 4 && path.substr(path.size() - 4) == ".yml"))
    return vectorizeGrid(readMapServer(path), vectorize);
  return readSegmentMap(path);
}

int runLocalize(const Args& a) {
  checkJsonTarget(a);
  const config::Configuration cfg = configuration(a);
  const auto t_map = std::chrono::steady_clock::now();
  std::vector<Segment> map = readMapSegments(a.positional(0), cfg.vectorize);
  if (map.empty()) throw InvalidArgument(a.positional(0) + ": the map has no wall segment to match against");
  LocalizerOptions lo = cfg.localizer;
  if (const auto d = a.maybe("decide")) lo.decide = parseDecision(*d);
  const VotingLocalizer localizer(map, lo);
  const double map_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_map).count();
  const auto log = readLog(a, a.positional(1));
  const std::size_t i = scanIndex(log, a.positional(2), "I");
  const std::string place = a.get("place");
  if (place != "odom" && place != "reference") throw InvalidArgument("--place must be odom or reference");
  const auto t0 = std::chrono::steady_clock::now();
  PartialMap partial = laser::extractPartialMap(log.scans[i].scan, cfg.extraction);
  for (const std::string& j_text : cli::splitList(a.get("with"), ',')) {
    const std::size_t j = scanIndex(log, j_text, "--with");
    const Pose2 T_ij = place == "odom" ? relativePose(log.scans[i].odom, log.scans[j].odom)
                                       : relativePose(log.scans[i].pose, log.scans[j].pose);
    for (const Segment& s : laser::extractPartialMap(log.scans[j].scan, cfg.extraction).segments)
      partial.segments.push_back(s.transformed(T_ij));
  }
  if (partial.segments.empty())
    throw InvalidArgument("scan " + std::to_string(i) + " of " + log.path + " has no segment to localize");
  const LocalizationResult r = localizer.localize(partial);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (!r.found) {
    std::printf("not found: no corner of the partial map (%zu segments, %zu corners) matches one of the map\n",
                partial.segments.size(), r.partial_corners);
  } else {
    std::printf("pose        x=%.4f m  y=%.4f m  theta=%.3f deg (scan %zu's robot in the map frame)\n", r.pose.x,
                r.pose.y, radToDeg(r.pose.theta), i);
    if (lo.decide == LocalizerDecision::SegmentVote)
      std::printf("score       %.3f (eq. 12 summed over the matching segment pairs)\n", r.score);
    else
      std::printf("score       %.3f (fraction of the partial map on the map's walls, less %.1f x the fraction of "
                  "its rays through a wall)\n", r.score, lo.conflict_weight);
    std::printf("runner-up   x=%.4f m  y=%.4f m  theta=%.3f deg  score %.3f\n", r.runner_up.x, r.runner_up.y,
                radToDeg(r.runner_up.theta), r.runner_up_score);
    std::printf("confidence  %.3f\n", r.confidence);
  }
  std::printf("work        %zu partial corners, %zu hypotheses, %zu local maxima, %zu refined\n", r.partial_corners,
              r.hypotheses, r.maxima, r.candidates);
  std::printf("time        %.2f ms (segment extraction included), %d thread(s); map: %zu segments, %zu corners, %.2f s\n",
              ms, localizer.threads(), localizer.mapSegments().size(), localizer.mapCorners().size(), map_s);
  std::printf("log pose    x=%.4f m  y=%.4f m  theta=%.3f deg (the pose on the log line, in the log's frame)\n",
              log.scans[i].pose.x, log.scans[i].pose.y, radToDeg(log.scans[i].pose.theta));
  if (const auto path = a.maybe("svg")) {
    SvgPicture pic;
    pic.segments(map, "#555555", 0.04);
    std::vector<Segment> moved;
    for (const auto& s : partial.segments) moved.push_back(s.transformed(r.pose));
    pic.segments(moved, "#c0392b", 0.06);
    pic.pose(r.pose, "#c0392b");
    writeFileAtomically(*path, pic.str());
    std::printf("wrote %s (grey: map, red: scan %zu at the pose found)\n", path->c_str(), i);
  }
  if (const auto path = a.maybe("json")) {
    Json j;
    j["found"] = r.found;
    j["x"] = reportNumber(r.pose.x);
    j["y"] = reportNumber(r.pose.y);
    j["theta"] = reportNumber(r.pose.theta);
    j["score"] = reportNumber(r.score);
    j["runner_up_x"] = reportNumber(r.runner_up.x);
    j["runner_up_y"] = reportNumber(r.runner_up.y);
    j["runner_up_theta"] = reportNumber(r.runner_up.theta);
    j["runner_up_score"] = reportNumber(r.runner_up_score);
    j["confidence"] = reportNumber(r.confidence);
    j["decide"] = decisionName(lo.decide);
    j["hypotheses"] = r.hypotheses;
    j["ms"] = reportNumber(ms);
    j["threads"] = localizer.threads();
    writeFileAtomically(*path, reportText(j));
    writeConfigBeside(*path, cfg);
    std::printf("wrote %s\n", path->c_str());
  }
  return 0;
}

// ---- relocalize ----
const CommandSpec kRelocalizeSpec{
    "relocalize", "LOG",
    "Protocol P2 (relocalize) of BENCHMARK.md: localizes scans in the map of the log's even scans\n"
    "with no prior, by hypothesis voting (paper section 2.4).",
    {"LOG"},
    {{"scans", "1|3", "scans per query: scan i alone, or scans i, i-2, i-4 placed by reference", "1"},
     {"map", "segments|grid", "complete map: the even scans' segments merged, or vectorized from their vote grid", "segments"},
     kDecide,
     kThreads,
     kConfig,
     {"json", "FILE", "also write the figures (and every query) as JSON (and the configuration beside it)", ""},
     {"limit", "N", "only the first N queries (0: all)", "0"},
     kSkipBad},
    "The complete map is every even scan's segments at its reference pose, merged where they\n"
    "overlap; queries are the scans i with i mod 10 = 1. A query is correct when it is found\n"
    "within 0.20 m and 3 deg of its reference pose. Times include the segment extraction of the\n"
    "query's scans; building the map is reported apart."};

int runRelocalizeCommand(const Args& a) {
  checkJsonTarget(a);
  const auto log = readLog(a, a.positional(0));
  const config::Configuration cfg = configuration(a);
  RelocalizeOptions o;
  o.localizer = cfg.localizer;
  o.extraction = cfg.extraction;
  o.map = parseMapSource(a.get("map"));
  if (const auto d = a.maybe("decide")) o.localizer.decide = parseDecision(*d);
  o.scans_per_query = static_cast<std::size_t>(intOption(a, "scans", 1, 3));
  if (o.scans_per_query == 2) throw InvalidArgument("--scans must be 1 or 3");
  o.threads = cfg.threads;
  o.limit = static_cast<std::size_t>(intOption(a, "limit", 0, std::numeric_limits<long>::max()));
  std::unique_ptr<ProgressBar> progress;
  const RelocalizeReport r = runRelocalize(log, o, [&](std::size_t done, std::size_t total) {
    if (!progress) progress = std::make_unique<ProgressBar>("queries", total);
    progress->update(done);
  });
  progress.reset();
  std::cout << relocalizeTable(r);
  std::printf("map: %zu segments (%s; %zu raw), %zu corners, built in %.2f s\n", r.map_segments,
              r.map.c_str(), r.map_raw_segments, r.map_corners, r.map_seconds);
  if (const auto path = a.maybe("json")) {
    writeFileAtomically(*path, relocalizeJson(r));
    writeConfigBeside(*path, cfg);
    std::printf("wrote %s\n", path->c_str());
  }
  return 0;
}

// ---- simulate ----
const CommandSpec kSimulateSpec{
    "simulate", "PLAN OUT_LOG",
    "Drives a simulated robot along a floor plan's waypoints and writes the laser log (CARMEN, with\n"
    "reference poses on FLASER lines and drifting odometry).",
    {"PLAN", "OUT_LOG"},
    {{"passes", "N", "drive the route N times", "1"},
     {"closed", "DOORS", "doors closed on each pass: ';' between passes, ',' between doors, e.g. 'd1,d2;d3'", ""},
     {"rays", "N", "rays over the 180 degree fan", "361"},
     {"seed", "N", "random seed of the range and odometry noise", "1"}},
    ""};

int runSimulate(const Args& a) {
  const sim::FloorPlan plan = sim::readFloorPlan(a.positional(0));
  sim::LaserSimOptions o;
  o.passes = static_cast<int>(intOption(a, "passes", 1, std::numeric_limits<int>::max()));
  o.rays = static_cast<std::size_t>(intOption(a, "rays", 3, 100000));
  o.seed = static_cast<std::uint32_t>(intOption(a, "seed", 0, std::numeric_limits<std::uint32_t>::max()));
  for (const std::string& pass : cli::splitList(a.get("closed"), ';'))
    o.closed_doors_per_pass.push_back(cli::splitList(pass, ','));
  const laser::CarmenLog log = sim::simulateLog(plan, o);
  laser::writeCarmenLog(a.positional(1), log);
  std::printf("wrote %s: %zu scans of %zu rays\n", a.positional(1).c_str(), log.scans.size(), o.rays);
  return 0;
}

// ---- evaluate ----
// Two forms: `TRAJ.tum LOG` (P3: ATE and RPE against the log's reference poses) and, with --relations,
// `TRAJ.tum [LOG]` (P3b: the verified relations, and P3 too when LOG is given). cli::Args counts the
// positionals exactly, so the one-positional form has its own spec; both list the same options.
const std::vector<cli::OptionSpec> kEvaluateOptions{
    {"spacing", "METRES", "RPE: distance between the reference positions of the two poses", "1.0"},
    {"relations", "FILE", "also score against verified relations (P3b; ../shared/datasets/relations/*.relations)", ""},
    {"scanmap", "FILE", "with --relations: TRAJ is of a corrected log, put on the raw clock by this scan map", ""},
    {"json", "FILE", "also write the figures as JSON", ""},
    kSkipBad};
const std::string kEvaluateDetails =
    "Poses are associated by stamp (nearest within 1 ms). The log's stamps are its FLASER ipc\n"
    "timestamps, or the scan indices when those are not strictly increasing (the rule of the\n"
    "trajectories selfloc writes). ATE: RMSE of the positions after the best rigid SE(2) alignment. RPE: mean\n"
    "translation and rotation error of the relative motions between poses --spacing apart.\n"
    "Relations (P3b): a relation (t1, t2, D) is used when TRAJ has a pose within 20 us of t1 and of t2\n"
    "(raw ipc stamps); otherwise it is skipped and counted, never bridged. With Delta = P(t1)^-1 P(t2):\n"
    "translational error |t(Delta) - t(D)| (the benchmark's), |t(Delta D^-1)| (Cartographer's) and\n"
    "rotational |wrap(theta(Delta) - theta(D))|; mean and sample standard deviation of each.";
const CommandSpec kEvaluateSpec{
    "evaluate", "TRAJ.tum LOG | TRAJ.tum [LOG] --relations FILE [--scanmap FILE]",
    "Scores a TUM trajectory against a log's reference poses (ATE and RPE of protocol P3) or against\n"
    "verified relations (protocol P3b).",
    {"TRAJ.tum", "LOG"}, kEvaluateOptions, kEvaluateDetails};
const CommandSpec kEvaluateRelationsSpec{kEvaluateSpec.name, kEvaluateSpec.usage, kEvaluateSpec.summary,
                                         {"TRAJ.tum"}, kEvaluateOptions, kEvaluateDetails};

nlohmann::json numberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

int runEvaluate(const Args& a, bool with_log) {
  checkJsonTarget(a);
  const double spacing = a.getDouble("spacing");
  if (!(spacing > 0)) throw InvalidArgument("--spacing must be > 0");
  const auto relations_path = a.maybe("relations"), scanmap_path = a.maybe("scanmap");
  if (scanmap_path && !relations_path) throw InvalidArgument("--scanmap needs --relations");
  const Trajectory estimate = readTum(a.positional(0));
  std::optional<laser::CarmenLog> log;
  std::optional<AlignedErrors> e;
  if (with_log) {
    log = readLog(a, a.positional(1));
    e = evaluateTrajectory(estimate, referenceTrajectory(*log), spacing);
    std::printf("poses       %zu of %zu associated with the %zu reference poses of %s\n", e->poses, estimate.size(),
                log->scans.size(), log->path.c_str());
    std::printf("ATE RMSE    %.4f m (alignment x=%.4f m  y=%.4f m  theta=%.3f deg)\n", e->ate_rmse_m, e->alignment.x,
                e->alignment.y, radToDeg(e->alignment.theta));
    if (e->rpe_pairs > 0)
      std::printf("RPE (%g m)   %.4f m  %.3f deg  (mean over %zu pairs)\n", spacing, e->rpe_trans_m, e->rpe_rot_deg,
                  e->rpe_pairs);
    else
      std::printf("RPE (%g m)   n/a (no two associated poses are %g m apart)\n", spacing, spacing);
  }
  std::optional<RelationReport> rel;
  std::optional<RawClockTrajectory> raw;
  if (relations_path) {
    const std::vector<Relation> relations = readRelations(*relations_path);
    if (scanmap_path) {
      raw = toRawClock(estimate, readScanMap(*scanmap_path));
      std::printf("scan map    %zu of %zu poses put on the raw clock by %s (stamps read as %s)\n",
                  raw->trajectory.size(), estimate.size(), scanmap_path->c_str(),
                  raw->by_index ? "scan indices" : "corrected-log stamps");
    }
    rel = evaluateRelations(raw ? raw->trajectory : estimate, relations);
    std::printf("relations   %zu of %zu used (%zu skipped: %zu stamps without a pose within 20 us) from %s\n",
                rel->used, rel->relations, rel->skipped, rel->missing_stamps, relations_path->c_str());
    if (rel->used > 0) {
      std::printf("trans       %.4f +- %.4f m  |t(Delta) - t(D)| (benchmark)\n", rel->trans_m.mean, rel->trans_m.std);
      std::printf("trans carto %.4f +- %.4f m  |t(Delta D^-1)| (Cartographer)\n", rel->trans_cartographer_m.mean,
                  rel->trans_cartographer_m.std);
      std::printf("rot         %.3f +- %.3f deg\n", rel->rot_deg.mean, rel->rot_deg.std);
    }
  }
  if (const auto path = a.maybe("json")) {
    if (!rel) {
      // The P3 JSON as it always was.
      Json j;
      j["protocol"] = "P3 evaluate";
      j["trajectory"] = a.positional(0);
      j["log"] = log->path;
      j["spacing_m"] = reportNumber(spacing);
      j["estimate_poses"] = estimate.size();
      writeErrorFields(j, *e);
      writeFileAtomically(*path, reportText(j));
    } else {
      Json j;
      j["protocol"] = with_log ? "P3 evaluate + P3b relations" : "P3b relations";
      j["trajectory"] = a.positional(0);
      j["estimate_poses"] = estimate.size();
      if (with_log) {
        j["log"] = log->path;
        j["spacing_m"] = spacing;
        j["poses"] = e->poses;
        j["ate_rmse_m"] = numberOrNull(e->ate_rmse_m);
        j["rpe_trans_m"] = numberOrNull(e->rpe_trans_m);
        j["rpe_rot_deg"] = numberOrNull(e->rpe_rot_deg);
        j["rpe_pairs"] = e->rpe_pairs;
      }
      j["relations_file"] = *relations_path;
      if (raw) {
        j["scanmap"] = *scanmap_path;
        j["scanmap_poses"] = raw->trajectory.size();
        j["scanmap_unmapped"] = raw->unmapped;
      }
      j["relations"] = rel->relations;
      j["used"] = rel->used;
      j["skipped"] = rel->skipped;
      j["missing_stamps"] = rel->missing_stamps;
      const auto moments = [&](const char* key, const Moments& m, const char* unit) {
        j[std::string(key) + "_mean_" + unit] = numberOrNull(m.mean);
        j[std::string(key) + "_std_" + unit] = numberOrNull(m.std);
      };
      moments("trans", rel->trans_m, "m");
      moments("trans_cartographer", rel->trans_cartographer_m, "m");
      moments("rot", rel->rot_deg, "deg");
      moments("trans_sq", rel->trans_sq_m2, "m2");
      moments("trans_cartographer_sq", rel->trans_cartographer_sq_m2, "m2");
      moments("rot_sq", rel->rot_sq_deg2, "deg2");
      j["trans_max_m"] = numberOrNull(rel->trans_max_m);
      j["rot_max_deg"] = numberOrNull(rel->rot_max_deg);
      writeFileAtomically(*path, reportText(j));
    }
    std::printf("wrote %s\n", path->c_str());
  }
  return 0;
}

// `selfloc evaluate ...` (argv[0] is "evaluate"): the one-positional form when it parses and has
// --relations, else the two-positional form (whose errors and help are P3's as before).
int runEvaluateCommand(int argc, char** argv) {
  std::optional<Args> one;
  try {
    one.emplace(kEvaluateRelationsSpec, argc, argv, 1);
  } catch (const InvalidArgument&) {
  }
  if (one && !one->help() && one->maybe("relations")) return runEvaluate(*one, false);
  const Args a(kEvaluateSpec, argc, argv, 1);
  if (a.help()) {
    std::fputs(cli::helpText(kEvaluateSpec).c_str(), stdout);
    return 0;
  }
  return runEvaluate(a, true);
}

// ---- integrate ----
const CommandSpec kIntegrateSpec{
    "integrate", "LOG",
    "Integrates a whole laser log into a trajectory and a map (protocol P3; paper section 4 and the\n"
    "vote grid of section 2.3), without the log's reference poses.",
    {"LOG"},
    {{"out", "DIR", "output folder: trajectory.tum, map.yaml + map.pgm, map.png, segments.svg, report.json", "out"},
     {"no-odometry", "", "do not use the ODOM lines as a prior (the last motion is the guess instead)", ""},
     {"no-loop-closure", "", "open loop: no loop-closure edges, no pose-graph optimization", ""},
     {"local-map", "N", "previous scans whose segments form the local map each scan is matched onto "
      "(default: the configuration's, 5)", ""},
     kThreads,
     kConfig,
     kSkipBad},
    "Each scan is matched onto a local map of the previous ones, with the odometry increment (ODOM\n"
    "lines) as the prior where the log has it, and refined on the points of the last scans; a scan\n"
    "no match holds keeps the prior and counts as a fallback. Loops are proposed near the estimate\n"
    "and by relocalization, verified on the points, and closed in a pose graph (Ceres). When the log\n"
    "carries reference poses, report.json holds ATE\n"
    "and RPE(1 m) against them (P3). The whole set is written into a temporary folder beside DIR and\n"
    "swapped in, so a kill leaves DIR wholly old or wholly new; DIR must be new or hold only these outputs."};

int runIntegrate(const Args& a) {
  const std::vector<std::string> names(kIntegrationFiles.begin(), kIntegrationFiles.end());
  checkOutputFolder(a.get("out"), names, "--out");
  const auto log = readLog(a, a.positional(0));
  std::size_t valid_rays = 0;
  for (const laser::LogScan& s : log.scans)
    for (std::size_t k = 0; k < s.scan.ranges.size(); ++k) valid_rays += s.scan.valid(k);
  if (valid_rays == 0)
    throw InvalidArgument(log.path + ": no valid ray in " + std::to_string(log.scans.size()) +
                          " scans (every range outside (" + std::to_string(log.scans.front().scan.range_min) + ", " +
                          std::to_string(log.scans.front().scan.range_max) + ") m): nothing to integrate");
  config::Configuration cfg = configuration(a);
  if (a.flag("no-odometry")) cfg.integrate.use_odometry = false;
  if (a.flag("no-loop-closure")) cfg.integrate.loop_closure = false;
  if (a.maybe("local-map")) cfg.integrate.local_map_scans = static_cast<std::size_t>(intOption(a, "local-map", 1, 1000));
  const IntegrateOptions& o = cfg.integrate;
  std::unique_ptr<ProgressBar> progress;
  std::unique_ptr<ProgressBar> loop_progress;
  std::size_t loop_total = 0;
  const IntegrationResult r = integrateLog(
      log, o,
      [&](std::size_t done, std::size_t total) {
        if (!progress) progress = std::make_unique<ProgressBar>("scans", total);
        progress->update(done);
      },
      cfg.extraction,
      [&](std::size_t done, std::size_t total) {
        // The loop search after the last scan: its own bar, anew for each round (the total grows by
        // the round's loop ends).
        progress.reset();
        if (!loop_progress || total != loop_total) {
          loop_progress.reset();
          loop_progress = std::make_unique<ProgressBar>("loop ends", total);
          loop_total = total;
        }
        loop_progress->update(std::min(done, total));
      });
  progress.reset();
  loop_progress.reset();
  // Corrected Radish logs and selfloc's simulated logs carry the reference pose on every FLASER line.
  IntegrationReport report = reportOf(log, r, o.use_odometry && r.odometry_intervals > 0, true);
  report.loop_closure = o.loop_closure;
  const std::string png = writeIntegrationOutputs(log, r, report, a.get("out"), cfg.segment_map, cfg.vote_grid,
                                                  {{"config.yaml", config::configurationYaml(cfg)}});
  std::printf("integrated %zu scans in %.2f s (%.0f scans/s), %zu fallback(s), %zu anchored, odometry %s, ",
              report.scans, report.seconds, report.seconds > 0 ? report.scans / report.seconds : 0.0,
              report.fallbacks, report.anchored_steps, report.odometry ? "used" : "not used");
  if (o.loop_closure)
    std::printf("%zu loop edge(s) of %zu tried\n", r.loops, r.loops_tried);
  else
    std::printf("loop closure off\n");
  if (report.errors)
    std::printf("against the reference poses: ATE %.3f m, RPE(1 m) %.3f m / %.2f deg, map free-cell IoU %.3f\n",
                report.errors->ate_rmse_m, report.errors->rpe_trans_m, report.errors->rpe_rot_deg,
                report.map_free_iou.value_or(0.0));
  std::printf("wrote %s/{trajectory.tum, map.yaml, map.pgm, map.png, segments.svg, report.json, config.yaml}\n",
              a.get("out").c_str());
  std::printf("picture: %s\n", png.c_str());
  return 0;
}

// ---- config ----
const CommandSpec kConfigSpec{
    "config", "", "Prints the resolved configuration: the defaults, or FILE over them (YAML).",
    {},
    {kConfig, kThreads},
    "Every knob of every command, with its unit. Save it, change a value, and pass it to any command\n"
    "with --config FILE; keys the program does not know are an error naming the key and line.\n"
    "robot/config/defaults.yaml is this output for the defaults."};

int runConfig(const Args& a) {
  std::fputs(config::configurationYaml(configuration(a)).c_str(), stdout);
  return 0;
}

struct Command {
  const CommandSpec* spec;
  int (*run)(const Args&);
};
const Command kCommands[] = {
    {&kMatchSpec, runMatch},
    {&kSegmentsSpec, runSegments},
    {&kPairsSpec, runPairsCommand},
    {&kLocalizeSpec, runLocalize},
    {&kRelocalizeSpec, runRelocalizeCommand},
    {&kSimulateSpec, runSimulate},
    {&kIntegrateSpec, runIntegrate},
    {&kConfigSpec, runConfig},
};

// Groups of subcommands that parse their own arguments (robot/cli/NAME_command.cpp), one line each.
const cli::CommandGroup kGroups[] = {
    {"evaluate", "scores a TUM trajectory: ATE and RPE against a log (P3), verified relations (P3b)", runEvaluateCommand},
    {"plan", "plans a path on a map; `plan explore` explores a simulated plan; `plan bench`", cli::runPlanCommand},
    {"coop", "cooperative localization of n robots: distributed Kalman update over DDS (section 5)", runCoopCommand},
    {"bench", "benchmarks: scaling (P4 thread scaling), moments (the moment image), plan (visibility graph)", cli::runBenchCommand},
    {"floorcam", "floor camera: calibrate, compare, simulate (paper section 2)", cli::runFloorcamCommand},
    {"omni", "omnidirectional camera: edges, simulate, bench (CAMERA.md section 2)", cli::runOmniCommand},
    {"serve", "live localization service over gRPC (robot/service/selfloc.proto)", cli::runServeCommand},
    {"replay", "streams a log into a running service as live robots; latency and errors", cli::runReplayCommand},
};

void printUsage(std::FILE* f) {
  std::fprintf(f,
               "selfloc: self-localization of mobile robots by map matching (Gini et al.)\n\n"
               "usage: selfloc COMMAND [arguments] [options]    (selfloc COMMAND --help for details)\n\n"
               "commands:\n");
  for (const auto& c : kCommands) {
    std::string first = c.spec->summary.substr(0, c.spec->summary.find('\n'));
    std::fprintf(f, "  %-10s %s\n", c.spec->name.c_str(), first.c_str());
  }
  for (const auto& g : kGroups)
    if (g.name) std::fprintf(f, "  %-10s %s\n", g.name, g.summary);
}

}  // namespace
}  // namespace selfloc

int main(int argc, char** argv) {
  using namespace selfloc;
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") ||
      !std::strcmp(argv[1], "help")) {
    printUsage(argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  // The names the issues give: `simulate floorcam|omni|explore` and `bench plan` are the groups'
  // own `floorcam simulate`, `omni simulate`, `plan explore` and `plan bench`.
  std::vector<char*> alias(argv, argv + argc);
  if (argc >= 3) {
    const std::string first = argv[1], second = argv[2];
    const auto swap = [&](const char* group, const char* sub) {
      alias[1] = const_cast<char*>(group);
      alias[2] = const_cast<char*>(sub);
      argv = alias.data();
    };
    if (first == "simulate" && second == "floorcam") swap("floorcam", "simulate");
    else if (first == "simulate" && second == "omni") swap("omni", "simulate");
    else if (first == "simulate" && second == "explore") swap("plan", "explore");
    else if (first == "bench" && second == "plan") swap("plan", "bench");
  }
  for (const auto& c : kCommands) {
    if (c.spec->name != argv[1]) continue;
    try {
      const cli::Args args(*c.spec, argc, argv, 2);
      if (args.help()) {
        std::fputs(cli::helpText(*c.spec).c_str(), stdout);
        return 0;
      }
      return c.run(args);
    } catch (const Error& e) {
      std::fprintf(stderr, "selfloc: error: %s\n", e.what());
      return 1;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "selfloc: error: unexpected: %s\n", e.what());
      return 1;
    }
  }
  for (const auto& g : kGroups) {
    if (!g.name || std::strcmp(g.name, argv[1]) != 0) continue;
    try {
      return g.run(argc - 1, argv + 1);
    } catch (const Error& e) {
      std::fprintf(stderr, "selfloc: error: %s\n", e.what());
      return 1;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "selfloc: error: unexpected: %s\n", e.what());
      return 1;
    }
  }
  std::fprintf(stderr, "selfloc: error: unknown command '%s' (see selfloc --help)\n", argv[1]);
  return 2;
}
