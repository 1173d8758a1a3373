#include "engine/mapping/integrator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

#include "engine/error.h"

namespace selfloc {

bool ScanOdometry::any() const { return std::find(measured.begin(), measured.end(), true) != measured.end(); }

void IntegrateOptions::validate() const {
  if (local_map_scans < 1) throw InvalidArgument("local_map_scans must be >= 1");
  if (!(min_measure_fraction >= 0 && min_measure_fraction <= 1))
    throw InvalidArgument("min_measure_fraction must be in [0, 1]");
  if (threads < 0) throw InvalidArgument("threads must be >= 0");
  if (!(weak_match_margin >= 0 && weak_match_margin <= 1)) throw InvalidArgument("weak_match_margin must be in [0, 1]");
  if (submap_scans < 1) throw InvalidArgument("submap_scans must be >= 1");
  if (!(submap_min_inliers >= 0 && submap_min_inliers <= 1 && recovery_min_inliers >= 0 && recovery_min_inliers <= 1))
    throw InvalidArgument("submap_min_inliers and recovery_min_inliers must be in [0, 1]");
  if (!(submap_max_shift > 0)) throw InvalidArgument("submap_max_shift must be > 0");
  if (!(recovery_gate_translation > 0 && recovery_gate_rotation_deg > 0 && recovery_rotation_step_deg > 0 &&
        recovery_max_rotation_deg >= 0))
    throw InvalidArgument("recovery gates and rotation step must be > 0");
  if (!(odometry_sigma_translation >= 0 && odometry_sigma_rotation_deg > 0))
    throw InvalidArgument("odometry sigmas must be >= 0 (translation) and > 0 (rotation)");
  if (!(search_conflict_weight >= 0 && search_free_margin >= 0 && search_motion_weight_rotation >= 0 &&
        search_motion_weight_translation >= 0))
    throw InvalidArgument("search conflict and motion weights and search_free_margin must be >= 0");
  if (!(search_min_inliers >= 0 && search_min_inliers <= 1)) throw InvalidArgument("search_min_inliers must be in [0, 1]");
  if (!(search_guess_margin >= 0 && search_restart_offset >= 0 && search_restart_rotation_deg >= 0))
    throw InvalidArgument("search_guess_margin and the search restart offsets must be >= 0");
  if (!(guess_sigma_translation >= 0 && guess_sigma_rotation_deg > 0))
    throw InvalidArgument("guess_sigma_translation must be >= 0 and guess_sigma_rotation_deg > 0");
  if (!(anchored_min_inliers >= 0 && anchored_min_inliers <= 1))
    throw InvalidArgument("anchored_min_inliers must be in [0, 1]");
  if (!(anchored_max_shift > 0 && anchored_max_rotation_deg > 0))
    throw InvalidArgument("anchored_max_shift and anchored_max_rotation_deg must be > 0");
  if (!(search_trigger_inliers >= 0 && search_trigger_inliers <= 1))
    throw InvalidArgument("search_trigger_inliers must be in [0, 1]");
  if (!(alternative_margin >= 0 && alternative_min_distance > 0))
    throw InvalidArgument("alternative_margin must be >= 0 and alternative_min_distance > 0");
  if (search_conflict_scans < 1) throw InvalidArgument("search_conflict_scans must be >= 1");
  if (!(check_min_inliers >= 0 && check_min_inliers <= 1 && check_max_conflict >= 0 && check_max_conflict <= 1))
    throw InvalidArgument("check_min_inliers and check_max_conflict must be in [0, 1]");
  if (!(check_max_chi2 > 0)) throw InvalidArgument("check_max_chi2 must be > 0");
  search.validate();
  point_map.validate();
  point_match.validate();
  if (loop_closure) loops.validate();
}

namespace {

// A start of the point refinement, and how far the refinement may turn from it (radians).
struct Start {
  Pose2 T;
  double max_rotation = 0.0;
};

// A start next to an earlier one ends where that one did: it need not be refined again.
bool repeatsEarlierStart(const std::vector<Start>& starts, std::size_t i) {
  const Pose2& t = starts[i].T;
  return std::any_of(starts.begin(), starts.begin() + static_cast<long>(i), [&](const Start& e) {
    return std::hypot(e.T.x - t.x, e.T.y - t.y) < 0.01 && std::abs(wrapAngle(e.T.theta - t.theta)) < 0.002;
  });
}

struct Refined {
  Pose2 T;
  std::size_t inliers = 0;
  Eigen::Matrix3d hessian;
};

// Refines the scan on the submap from each start; the refined pose most returns agree with, among
// those at least `min_inliers` of the returns agree with and that moved less than `max_shift` metres
// (and their start's rotation bound). A later start must beat an earlier one by more than `margin`
// of the returns: starts come in order of belief, and along a featureless corridor every start
// holds about as many returns.
std::optional<Refined> refineBest(const PointMap& submap, const ScanPoints& scan, const std::vector<Start>& starts,
                                  double max_shift, double min_inliers, double margin, const PointMatchOptions& options,
                                  const std::optional<PosePrior>& prior) {
  std::optional<Refined> best;
  for (std::size_t i = 0; i < starts.size(); ++i) {
    const Start& s = starts[i];
    if (repeatsEarlierStart(starts, i)) continue;
    const PointMatchResult pm = matchScanToMap(submap, scan, s.T, options, prior);
    if (!pm.ok || pm.inlier_fraction < min_inliers) continue;
    if (std::hypot(pm.T_map_scan.x - s.T.x, pm.T_map_scan.y - s.T.y) >= max_shift ||
        std::abs(wrapAngle(pm.T_map_scan.theta - s.T.theta)) >= s.max_rotation)
      continue;
    if (!best || static_cast<double>(pm.inliers) > static_cast<double>(best->inliers) + margin * static_cast<double>(scan.size()))
      best = Refined{pm.T_map_scan, pm.inliers, pm.hessian};
  }
  return best;
}

// The fraction of returns that contradict the other side's free space, with scan k at T (frame of the
// last scan): scan k's returns inside the free space of scans first..k-1, and their returns inside
// scan k's. The corner measure and the point inliers cannot tell a corridor one door off or a scan
// turned half round from the truth; the space the scans saw empty can: few returns contradict it at
// the truth, many at a wrong pose that holds as many inliers.
double freeConflict(const std::vector<PartialMap>& maps, const std::vector<ScanPoints>& points,
                    const std::vector<Pose2>& poses, std::size_t first, std::size_t k, const Pose2& T, double margin) {
  const Pose2 to_prev = poses[k - 1].inverse();
  std::vector<Pose2> to_scan;  // frame of k-1 -> sensor frame of scan j
  for (std::size_t j = first; j < k; ++j) to_scan.push_back((to_prev * poses[j] * maps[j].free_space.sensor).inverse());
  std::size_t conflict = 0, total = points[k].size();
  for (const Vec2& p : points[k].points) {
    const Vec2 q = T.apply(p);
    bool inside = false;
    for (std::size_t j = first; j < k && !inside; ++j)
      inside = maps[j].free_space.containsInSensorFrame(to_scan[j - first].apply(q), margin);
    conflict += inside;
  }
  const Pose2 to_k = (T * maps[k].free_space.sensor).inverse();
  for (std::size_t j = first; j < k; ++j) {
    const Pose2 T_kj = to_k * to_prev * poses[j];
    for (const Vec2& p : points[j].points) conflict += maps[k].free_space.containsInSensorFrame(T_kj.apply(p), margin);
    total += points[j].size();
  }
  return total ? static_cast<double>(conflict) / static_cast<double>(total) : 0.0;
}

// A step without odometry placed by hypotheses (IntegrateOptions::search_without_odometry): the
// corner match gated around the last motion, the last motion itself, the prior-free corner match and
// the best poses of a window search on the submap of the scans before k, each refined on that
// submap and judged by the returns that agree less those that contradict, less a little for an
// unlikely motion. Empty when none holds. `alternatives`: the other placements that score almost as
// well, far enough from the winner (IntegrateOptions::alternative_margin).
std::optional<Refined> placeByHypotheses(const Matcher& matcher, const PartialMap& local, const IntegrationResult& out,
                                         const std::vector<ScanPoints>& points, std::size_t k,
                                         const std::optional<Prior>& prior, const IntegrateOptions& options,
                                         std::vector<StepAlternative>& alternatives) {
  const Pose2 to_prev = out.poses[k - 1].inverse();
  const double rotation_gate = degToRad(options.prior_max_rotation_deg);
  std::vector<Start> starts;
  if (prior) {
    const MatchResult g = matcher.match(local, out.maps[k], prior);
    if (g.found) starts.push_back({g.T_1_2, rotation_gate});
  }
  const std::size_t gated_end = starts.size();  // the corner match gated around the last motion
  if (prior) starts.push_back({prior->T_1_2, rotation_gate});
  const MatchResult f = matcher.match(local, out.maps[k]);  // the paper's prior-free integration
  if (f.found) starts.push_back({f.T_1_2, rotation_gate});
  const std::size_t first_p = k > options.submap_scans ? k - options.submap_scans : 0;
  std::vector<ScanPoints> around;
  for (std::size_t j = first_p; j < k; ++j) around.push_back(points[j].transformed(to_prev * out.poses[j]));
  const PointMap submap(around, options.point_map);
  for (const PoseCandidate& c : searchScanOnMap(submap, points[k], Pose2(), options.search))
    starts.push_back({c.T_map_scan, rotation_gate});
  const std::size_t first_c = k > options.search_conflict_scans ? k - options.search_conflict_scans : 0;
  const Pose2 guess = prior ? prior->T_1_2 : Pose2();
  std::optional<PosePrior> guess_prior;
  if (prior && options.guess_sigma_translation > 0)
    guess_prior = PosePrior{guess, options.guess_sigma_translation, degToRad(options.guess_sigma_rotation_deg)};
  std::optional<Refined> best;
  double best_score = 0.0;
  bool best_is_gated = false;
  std::vector<std::pair<double, Pose2>> scored;  // every refined placement, in the order of the starts
  std::size_t restarts_begin = std::numeric_limits<std::size_t>::max();  // the local restarts, below
  // Refines start i and scores it; true when it is the corner match around the last motion and holds
  // the scan so well that no other start need be tried.
  const auto consider = [&](std::size_t i) {
    const Start& s = starts[i];
    if (repeatsEarlierStart(starts, i)) return false;
    // Turned further than the search window: in a corridor, most often its mirror image.
    if (std::abs(s.T.theta) > options.search.window_rotation) return false;
    const PointMatchResult pm = matchScanToMap(submap, points[k], s.T, options.point_match, guess_prior);
    if (!pm.ok || pm.inlier_fraction < options.search_min_inliers) return false;
    if (std::abs(pm.T_map_scan.theta) > options.search.window_rotation) return false;
    if (std::hypot(pm.T_map_scan.x - s.T.x, pm.T_map_scan.y - s.T.y) >= options.submap_max_shift ||
        std::abs(wrapAngle(pm.T_map_scan.theta - s.T.theta)) >= s.max_rotation)
      return false;
    const double conflict =
        freeConflict(out.maps, points, out.poses, first_c, k, pm.T_map_scan, options.search_free_margin);
    const double score = pm.inlier_fraction - options.search_conflict_weight * conflict -
                         options.search_motion_weight_rotation * std::abs(pm.T_map_scan.theta) -
                         options.search_motion_weight_translation *
                             std::hypot(pm.T_map_scan.x - guess.x, pm.T_map_scan.y - guess.y);
    scored.emplace_back(score, pm.T_map_scan);
    // Against the corner match around the last motion, another pose needs a margin: along a
    // regular path that match is usually right, and a corridor offers aliases as good to within a
    // few returns.
    const double margin = (best_is_gated && i >= gated_end) || i >= restarts_begin ? options.search_guess_margin : 0.0;
    if (!best || score > best_score + margin) {
      best = Refined{pm.T_map_scan, pm.inliers, pm.hessian}, best_score = score;
      best_is_gated = i < gated_end;
    }
    // The corner match around the last motion holds the scan well: a regular path, no search
    // (and no alias of a periodic corridor to pick).
    return i + 1 == gated_end && pm.inlier_fraction >= options.search_trigger_inliers;
  };
  bool settled = false;
  for (std::size_t i = 0; i < starts.size() && !settled; ++i) settled = consider(i);
  // Local restarts (IntegrateOptions::search_restart_offset): the window search keeps one pose per
  // non-maximum-suppression cell, so a narrow basin of the refinement within that cell of a stronger
  // pose is never started from; the contenders are started again from a grid around themselves. Only
  // when the winner holds fewer returns than a sequential refinement must (submap_min_inliers): with
  // more overlap the basins are wide and the search's poses lie in them.
  if (!settled && best && options.search_restart_offset > 0 &&
      static_cast<double>(best->inliers) < options.submap_min_inliers * static_cast<double>(points[k].size())) {
    restarts_begin = starts.size();
    for (const Pose2& T : restartStarts(scored, best_score, options)) starts.push_back({T, rotation_gate});
    for (std::size_t i = restarts_begin; i < starts.size(); ++i) consider(i);
  }
  alternatives.clear();
  if (!best) return best;
  // Best first; ties keep the order of the starts, so the result does not depend on anything else.
  std::stable_sort(scored.begin(), scored.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  const auto far = [&](const Pose2& a, const Pose2& b) {
    return std::hypot(a.x - b.x, a.y - b.y) >= options.alternative_min_distance;
  };
  for (const auto& [score, T] : scored) {
    if (score < best_score - options.alternative_margin) break;
    bool apart = far(T, best->T);
    for (const StepAlternative& a : alternatives) apart = apart && far(T, a.T);
    if (apart) alternatives.push_back({T, best_score - score});
  }
  return best;
}

}  // namespace

std::vector<Pose2> restartStarts(const std::vector<std::pair<double, Pose2>>& scored, double best_score,
                                 const IntegrateOptions& options) {
  const double d = options.search_restart_offset, r = degToRad(options.search_restart_rotation_deg);
  std::vector<Pose2> contenders;  // distinct: the grid around one covers those within half a step of it
  for (const auto& entry : scored) {
    // Not a structured binding: clang 14 cannot capture one in the lambda below.
    const double score = entry.first;
    const Pose2& T = entry.second;
    if (score < best_score - options.alternative_margin) continue;
    const bool seen = std::any_of(contenders.begin(), contenders.end(), [&](const Pose2& c) {
      return std::hypot(c.x - T.x, c.y - T.y) < d / 2 && std::abs(wrapAngle(c.theta - T.theta)) < r / 2;
    });
    if (!seen) contenders.push_back(T);
  }
  std::vector<Pose2> starts;
  if (d <= 0) return starts;
  for (const Pose2& T : contenders)
    for (int ix = -1; ix <= 1; ++ix)
      for (int iy = -1; iy <= 1; ++iy)
        for (int ia = -1; ia <= 1; ++ia)
          if (ix || iy || ia) starts.push_back(Pose2(T.x + ix * d, T.y + iy * d, T.theta + ia * r));
  return starts;
}

IntegrationResult integrate(std::vector<PartialMap> maps, const ScanOdometry& odometry,
                            const IntegrateOptions& options,
                            const std::function<void(std::size_t, std::size_t)>& progress,
                            const LoopProgress& loop_progress) {
  options.validate();
  const auto t0 = std::chrono::steady_clock::now();
  MatcherOptions mo = options.matcher;
  mo.threads = options.threads;
  const Matcher matcher(mo);
  const ScanOdometry odom = options.use_odometry ? odometry : ScanOdometry{};

  IntegrationResult out;
  const std::size_t n = maps.size();
  out.maps = std::move(maps);
  out.poses.assign(n, Pose2());
  out.fallback.assign(n, false);
  out.anchored_step.assign(n, false);
  out.checked_step.assign(n, false);
  out.step_hessian.assign(n, Eigen::Matrix3d::Zero());
  out.step_alternatives.assign(n, {});
  std::vector<ScanPoints> points;
  points.reserve(n);
  for (const PartialMap& m : out.maps) points.push_back(scanPoints(m.free_space));

  out.scan_seconds.assign(n, 0.0);
  auto scan_start = std::chrono::steady_clock::now();
  const auto placed = [&](std::size_t k) {
    const auto now = std::chrono::steady_clock::now();
    out.scan_seconds[k] = std::chrono::duration<double>(now - scan_start).count();
    scan_start = now;
    if (progress) progress(k + 1, n);
  };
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
    if (!measured_prior && options.submap && options.search_without_odometry) {
      ++out.searched;
      if (const auto best = placeByHypotheses(matcher, local, out, points, k, prior, options, out.step_alternatives[k])) {
        out.poses[k] = out.poses[k - 1] * best->T;
        out.step_hessian[k] = best->hessian;
      } else {
        out.poses[k] = out.poses[k - 1] * fallback_motion;
        out.fallback[k] = true;
        ++out.fallbacks;
      }
      placed(k);
      continue;
    }
    MatchResult r = matcher.match(local, out.maps[k], prior);
    if (!measured_prior && (!r.found || r.measure_fraction < options.min_measure_fraction)) {
      // A guessed prior's basin holds no good match: search without it (the paper's setting) before
      // giving up on this scan. (Not against odometry: there a prior-free match that looks good is
      // more often an alias than a correction.)
      const MatchResult free = matcher.match(local, out.maps[k]);
      if (free.found && free.measure_fraction > r.measure_fraction) r = free;
    }
    Pose2 motion = r.T_1_2;
    bool fell_back = false;
    if (!r.found || r.measure_fraction < options.min_measure_fraction) {
      motion = fallback_motion;
      fell_back = true;
    }
    if (options.submap) {
      const std::size_t first_p = k > options.submap_scans ? k - options.submap_scans : 0;
      std::vector<ScanPoints> around;
      for (std::size_t j = first_p; j < k; ++j) around.push_back(points[j].transformed(to_prev * out.poses[j]));
      const PointMap submap(around, options.point_map);
      std::optional<PosePrior> odometry;
      if (measured_prior && options.odometry_sigma_translation > 0)
        odometry = PosePrior{prior->T_1_2, options.odometry_sigma_translation, degToRad(options.odometry_sigma_rotation_deg)};
      const double prior_rotation = degToRad(options.prior_max_rotation_deg);
      // From the segment pose and from the prior: where the segments went to a wrong basin (a
      // corridor one door off) the prior's basin often holds the points better.
      std::vector<Start> starts;
      if (!fell_back) starts.push_back({motion, options.submap_max_shift / 10});
      if (prior) starts.push_back({prior->T_1_2, prior_rotation});
      std::optional<Refined> best = refineBest(submap, points[k], starts, options.submap_max_shift, options.submap_min_inliers,
                                               measured_prior ? options.submap_odometry_margin : options.submap_guess_margin,
                                               options.point_match, odometry);
      if (fell_back && r.found) {
        // A segment match below min_measure_fraction is not trusted by its measure, but it is still
        // a start: a scan that shares only a few walls with its local map has a low measure, and where
        // the odometry turns several degrees wrong the prior's basin can end at the wrong heading
        // while the weak match lies near the truth. When another start holds the scan, the weak match
        // must hold weak_match_margin of the returns more than it.
        const std::optional<Refined> w =
            refineBest(submap, points[k], {{r.T_1_2, options.submap_max_shift / 10}}, options.submap_max_shift,
                       options.submap_min_inliers, 0.0, options.point_match, odometry);
        if (w && (!best || static_cast<double>(w->inliers) >
                               static_cast<double>(best->inliers) + options.weak_match_margin * static_cast<double>(points[k].size())))
          best = w;
      }
      if (!best && prior && options.recovery) {
        // Neither basin holds the scan: the prior is further off than its gate (odometry can turn tens
        // of degrees wrong). Wider: the segments within a wide gate, and the prior turned.
        starts.clear();
        Prior wide = *prior;
        wide.max_translation = options.recovery_gate_translation;
        wide.max_rotation = degToRad(options.recovery_gate_rotation_deg);
        const MatchResult w = matcher.match(local, out.maps[k], wide);
        if (w.found) starts.push_back({w.T_1_2, options.submap_max_shift / 10});
        const double step = degToRad(options.recovery_rotation_step_deg);
        for (double a = step; a <= degToRad(options.recovery_max_rotation_deg) + 1e-9; a += step)
          for (double sign : {1.0, -1.0}) starts.push_back({prior->T_1_2 * Pose2(0, 0, sign * a), prior_rotation});
        best = refineBest(submap, points[k], starts, options.submap_max_shift, options.recovery_min_inliers, 0.0,
                          options.point_match, std::nullopt);
      }
      if (!best && measured_prior && odometry && options.step_check) {
        // The step check (IntegrateOptions::step_check): the odometry-anchored refinement, kept when
        // it agrees with the odometry and the scan's returns judge it no worse than the odometry.
        const PointMatchResult pm = matchScanToMap(submap, points[k], prior->T_1_2, options.point_match, odometry);
        const double st = odometry->sigma_translation, sr = odometry->sigma_rotation;
        const Pose2& P = prior->T_1_2;
        const double chi2 = pm.ok ? (std::pow(pm.T_map_scan.x - P.x, 2) + std::pow(pm.T_map_scan.y - P.y, 2)) / (st * st) +
                                        std::pow(wrapAngle(pm.T_map_scan.theta - P.theta) / sr, 2)
                                  : 0.0;
        if (pm.ok && pm.inlier_fraction >= options.check_min_inliers && chi2 <= options.check_max_chi2) {
          const std::size_t first_c = k > options.search_conflict_scans ? k - options.search_conflict_scans : 0;
          const double c_refined =
              freeConflict(out.maps, points, out.poses, first_c, k, pm.T_map_scan, options.search_free_margin);
          const double c_odometry = freeConflict(out.maps, points, out.poses, first_c, k, P, options.search_free_margin);
          const double n_k = static_cast<double>(std::max<std::size_t>(1, points[k].size()));
          const double odometry_fraction =
              static_cast<double>(pointMapInliers(submap, points[k], P, options.point_match.inlier_distance)) / n_k;
          if (c_refined <= options.check_max_conflict &&
              pm.inlier_fraction - options.search_conflict_weight * c_refined >=
                  odometry_fraction - options.search_conflict_weight * c_odometry) {
            // The posterior information (returns and odometry) in the units of the point Hessian,
            // for the pose graph (registrationCovariance divides by the point sigma squared).
            Eigen::Matrix3d J = Eigen::Matrix3d::Identity();
            J(0, 2) = -pm.T_map_scan.y, J(1, 2) = pm.T_map_scan.x;
            const double ps = options.loops.point_sigma;
            const Eigen::Matrix3d W = Eigen::Vector3d(1 / (st * st), 1 / (st * st), 1 / (sr * sr)).asDiagonal();
            best = Refined{pm.T_map_scan, pm.inliers, pm.hessian + ps * ps * J.transpose() * W * J};
            ++out.anchored, out.anchored_step[k] = true, out.checked_step[k] = true;
          }
        }
      }
      if (!best && measured_prior && odometry && options.anchored_min_inliers > 0) {
        best = refineBest(submap, points[k], {{prior->T_1_2, degToRad(options.anchored_max_rotation_deg)}},
                          options.anchored_max_shift, options.anchored_min_inliers, 0.0, options.point_match, odometry);
        if (best) ++out.anchored, out.anchored_step[k] = true;
      }
      if (best) motion = best->T, fell_back = false, out.step_hessian[k] = best->hessian;
    }
    if (fell_back) {
      out.fallback[k] = true;
      ++out.fallbacks;
    }
    out.poses[k] = out.poses[k - 1] * motion;
    placed(k);
  }
  if (options.loop_closure) {
    // An anchored step is as uncertain as the odometry it leaned on: the graph weighs it like a
    // fallback, so the loops can still bend it (odometry off by tens of degrees ends anchored too).
    std::vector<bool> weak(n, false);
    for (std::size_t k = 0; k < n; ++k)
      weak[k] = out.fallback[k] || (options.check_weak && out.checked_step[k]) ||
                (options.anchored_weak && out.anchored_step[k] && !out.checked_step[k]);
    LoopClosureResult lc = closeLoops({out.maps, points, weak, out.step_hessian, &out.step_alternatives}, out.poses, matcher, options.loops,
                                      options.point_map, options.point_match, options.threads, loop_progress);
    for (std::size_t k = 0; k < n; ++k) out.scan_seconds[k] += lc.end_seconds[k];
    out.graph_seconds = lc.graph_seconds;
    out.loop_work = std::move(lc.end_work);
    out.poses = std::move(lc.poses);
    out.loop_edges = std::move(lc.loop_edges);
    out.loops = out.loop_edges.size();
    out.loops_tried = lc.tried;
    out.loops_relocalized = lc.relocalized;
    out.alternatives_taken = lc.alternatives_taken;
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace selfloc
