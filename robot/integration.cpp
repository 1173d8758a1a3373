#include "robot/integration.h"

#include <algorithm>
#include <chrono>

#include "engine/error.h"
#include "engine/point_refinement.h"
#include "engine/pose_graph.h"
#include "robot/odometry.h"

namespace selfloc {

void IntegrateOptions::validate() const {
  if (local_map_scans < 1) throw InvalidArgument("local_map_scans must be >= 1");
  if (!(min_measure_fraction >= 0 && min_measure_fraction <= 1))
    throw InvalidArgument("min_measure_fraction must be in [0, 1]");
  if (threads < 0) throw InvalidArgument("threads must be >= 0");
  extraction.validate();
}

namespace {

// Segments of scans [first, last] in the frame of scan `centre`, with that scan's free space.
PartialMap localMap(const IntegrationResult& r, std::size_t centre, std::size_t first, std::size_t last) {
  PartialMap m;
  m.free_space = r.maps[centre].free_space;
  const Pose2 to_centre = r.poses[centre].inverse();
  for (std::size_t j = first; j <= last; ++j) {
    const Pose2 T = to_centre * r.poses[j];
    for (const Segment& s : r.maps[j].segments) m.segments.push_back(s.transformed(T));
  }
  return m;
}

void closeLoops(const Matcher& matcher, const IntegrateOptions& o, IntegrationResult& r) {
  const std::size_t n = r.poses.size();
  if (n < o.loop_min_gap + 2) return;
  // The sequential edges, as integrated: a fallback is a guess and weighs less.
  std::vector<PoseEdge> sequential;
  for (std::size_t k = 1; k < n; ++k) {
    PoseEdge e;
    e.from = k - 1, e.to = k;
    e.T_from_to = r.poses[k - 1].inverse() * r.poses[k];
    e.sigma_translation = 0.05, e.sigma_rotation = 0.01;
    if (r.fallback[k]) e.sigma_translation = 0.3, e.sigma_rotation = 0.1;
    sequential.push_back(e);
  }
  std::vector<double> path(n, 0.0);  // distance travelled up to each scan
  for (std::size_t k = 1; k < n; ++k)
    path[k] = path[k - 1] + (r.poses[k].translation() - r.poses[k - 1].translation()).norm();

  for (int round = 0; round < o.loop_rounds; ++round) {
    std::vector<PoseEdge> loops;
    for (std::size_t k = o.loop_min_gap; k < n; k += o.loop_stride) {
      // The nearest older scans, at least loop_min_gap apart from each other too.
      std::vector<std::pair<double, std::size_t>> near;
      for (std::size_t j = 0; j + o.loop_min_gap <= k; ++j) {
        const double d = (r.poses[j].translation() - r.poses[k].translation()).norm();
        if (d < o.loop_radius) near.emplace_back(d, j);
      }
      std::sort(near.begin(), near.end());
      std::vector<std::size_t> chosen;
      for (const auto& [d, j] : near) {
        bool apart = true;
        for (std::size_t c : chosen) apart = apart && (j > c ? j - c : c - j) >= o.loop_min_gap;
        if (apart) chosen.push_back(j);
        if (chosen.size() >= o.loop_candidates) break;
      }
      if (chosen.empty()) continue;
      const PointSet pk(r.maps[k].free_space, 0.25, 0.05);
      for (std::size_t j : chosen) {
        ++r.loops_tried;
        const PartialMap around = localMap(r, j, j >= 2 ? j - 2 : 0, std::min(n - 1, j + 2));
        Prior p;
        p.T_1_2 = r.poses[j].inverse() * r.poses[k];
        p.max_translation = o.loop_gate_translation;
        p.max_rotation = degToRad(o.loop_gate_rotation_deg);
        const MatchResult m = matcher.match(around, r.maps[k], p);
        if (!m.found || m.measure_fraction < o.loop_min_fraction) continue;
        // The points must agree too: a corridor aliased by one door still matches its walls' segments,
        // but most of its returns then miss the other scan's.
        const PointSet pj(r.maps[j].free_space, 0.25, 0.05);
        if (pk.size() == 0 || static_cast<double>(pointInliers(pj, pk, m.T_1_2, 0.05)) <
                                  o.loop_min_point_inliers * static_cast<double>(pk.size()))
          continue;
        const PoseError correction = poseError(p.T_1_2, m.T_1_2);
        const double allowed = o.loop_max_correction + o.loop_drift_per_metre * (path[k] - path[j]);
        if (correction.trans > allowed) continue;
        PoseEdge e;
        e.from = j, e.to = k, e.T_from_to = m.T_1_2, e.loop = true;
        e.sigma_translation = 0.1, e.sigma_rotation = 0.03;
        loops.push_back(e);
      }
    }
    // Optimize, then drop the loops the optimized graph disagrees with (wrong loops that looked
    // right on their own: a corridor matched one door further), and optimize again without them.
    PoseGraphOptions po;
    po.threads = o.threads > 0 ? o.threads : 1;
    std::vector<Pose2> optimized = r.poses;
    for (int pass = 0; pass < 4 && !loops.empty(); ++pass) {
      // Graduated: a robust loss from the start would treat the large corrections a long loop
      // needs as outliers; the first pass lets every loop pull, the consistency check then judges.
      po.loop_loss_scale = pass == 0 ? 100.0 : 3.0;
      std::vector<PoseEdge> edges = sequential;
      edges.insert(edges.end(), loops.begin(), loops.end());
      optimized = optimizePoseGraph(r.poses, edges, po).poses;
      std::vector<PoseEdge> kept;
      for (const PoseEdge& e : loops) {
        const PoseError d = poseError(optimized[e.from].inverse() * optimized[e.to], e.T_from_to);
        if (d.trans < o.loop_consistency_translation && d.rot < degToRad(o.loop_consistency_rotation_deg))
          kept.push_back(e);
      }
      const bool stable = kept.size() == loops.size();
      loops = std::move(kept);
      if (stable) break;
    }
    r.loops = loops.size();
    r.loop_edges = loops;
    if (loops.empty()) break;
    r.poses = optimized;
  }
}

}  // namespace

IntegrationResult integrateLog(const laser::CarmenLog& log, const IntegrateOptions& options,
                               const std::function<void(std::size_t, std::size_t)>& progress) {
  options.validate();
  const auto t0 = std::chrono::steady_clock::now();
  MatcherOptions mo = options.matcher;
  mo.threads = options.threads;
  const Matcher matcher(mo);
  const ScanOdometry odom = options.use_odometry ? scanOdometry(log) : ScanOdometry{};

  IntegrationResult out;
  const std::size_t n = log.scans.size();
  out.maps.reserve(n);
  for (const auto& s : log.scans) out.maps.push_back(laser::extractPartialMap(s.scan, options.extraction));
  out.poses.assign(n, Pose2());
  out.fallback.assign(n, false);

  for (std::size_t k = 1; k < n; ++k) {
    // The local map: the last scans' segments in the frame of scan k-1, with scan k-1's free space.
    PartialMap local;
    local.free_space = out.maps[k - 1].free_space;
    const Pose2 to_prev = out.poses[k - 1].inverse();
    const std::size_t first = k > options.local_map_scans ? k - options.local_map_scans : 0;
    for (std::size_t j = k; j-- > first;) {
      const Pose2 T = to_prev * out.poses[j];
      for (const Segment& s : out.maps[j].segments) local.segments.push_back(s.transformed(T));
    }
    std::optional<Prior> prior;
    bool measured_prior = false;  // odometry, as opposed to a guess from the last motion
    Pose2 fallback_motion;  // kept when the match is poor: odometry, or no motion without it
    if (k - 1 < odom.measured.size() && odom.measured[k - 1]) {
      Prior p;
      p.T_1_2 = odom.increments[k - 1];
      p.max_translation = options.prior_max_translation;
      p.max_rotation = degToRad(options.prior_max_rotation_deg);
      prior = p;
      fallback_motion = p.T_1_2;
      measured_prior = true;
      ++out.odometry_intervals;
    }
    if (!prior && k >= 2) {
      // No odometry: the last motion (constant velocity) is the prior, with a wider gate.
      Prior p;
      p.T_1_2 = out.poses[k - 2].inverse() * out.poses[k - 1];
      p.max_translation = 2 * options.prior_max_translation;
      p.max_rotation = 2 * degToRad(options.prior_max_rotation_deg);
      prior = p;
      fallback_motion = p.T_1_2;
    }
    MatchResult r = matcher.match(local, out.maps[k], prior);
    if (!measured_prior && (!r.found || r.measure_fraction < options.min_measure_fraction)) {
      // A guessed prior's basin holds no good match: search without it (the paper's setting) before
      // giving up on this scan. (Against odometry, a prior-free match that looks good is more often
      // an alias than a correction: intel's ATE went from 2.4 m to 14 m with it.)
      const MatchResult free = matcher.match(local, out.maps[k]);
      if (free.found && free.measure_fraction > r.measure_fraction) r = free;
    }
    Pose2 motion = r.T_1_2;
    if (!r.found || r.measure_fraction < options.min_measure_fraction) {
      motion = fallback_motion;
      out.fallback[k] = true;
      ++out.fallbacks;
    }
    out.poses[k] = out.poses[k - 1] * motion;
    if (progress) progress(k + 1, n);
  }
  if (options.loop_closure) closeLoops(matcher, options, out);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace selfloc
