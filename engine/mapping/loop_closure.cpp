#include "engine/mapping/loop_closure.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <unordered_map>

#include "engine/error.h"
#include "engine/mapping/segment_map.h"

namespace selfloc {

void LoopClosureOptions::validate() const {
  if (stride < 1) throw InvalidArgument("loop stride must be >= 1");
  if (min_gap < 1) throw InvalidArgument("loop min_gap must be >= 1");
  if (!(radius >= 0 && gate_translation > 0 && gate_rotation_deg > 0))
    throw InvalidArgument("loop radius and gates must be > 0");
  if (relocalize_rebuild < 1) throw InvalidArgument("loop relocalize_rebuild must be >= 1");
  if (!(relocalize_max_gate > 0 && relocalize_reuse >= 0 && std::isfinite(relocalize_max_gate) &&
        std::isfinite(relocalize_reuse)))
    throw InvalidArgument("loop relocalize_max_gate must be > 0 and relocalize_reuse >= 0 (finite)");
  if (!(relocalize_cell > 0 && std::isfinite(relocalize_cell)) || relocalize_cell_scans < 1)
    throw InvalidArgument("loop relocalize_cell must be > 0 and relocalize_cell_scans >= 1");
  if (!(min_point_inliers >= 0 && min_point_inliers <= 1 && max_free_conflict >= 0 && max_free_conflict <= 1 &&
        marginal_min_point_inliers >= 0 && marginal_min_point_inliers <= 1 && marginal_max_free_conflict >= 0 &&
        marginal_max_free_conflict <= 1))
    throw InvalidArgument("loop verification fractions must be in [0, 1]");
  if (!(point_sigma > 0 && min_sigma_translation > 0 && min_sigma_rotation > 0 &&
        max_sigma_translation >= min_sigma_translation && max_sigma_rotation >= min_sigma_rotation))
    throw InvalidArgument("loop covariance sigmas must be > 0 and max >= min");
  if (!(sequential_sigma_translation > 0 && sequential_sigma_rotation > 0 && fallback_sigma_translation > 0 &&
        fallback_sigma_rotation > 0 && loop_sigma_translation > 0 && loop_sigma_rotation > 0))
    throw InvalidArgument("pose graph sigmas must be > 0");
  if (!(alternative_cost_ratio >= 0 && alternative_cost_ratio <= 1 && alternative_cost_tie >= 0))
    throw InvalidArgument("loop alternative_cost_ratio must be in [0, 1] and alternative_cost_tie >= 0");
  localizer.validate();
}

namespace {

// The scans' positions on a uniform grid: the scans within a radius of a point without a pass over
// the whole log (the loop search looks around every loop end). Scans are added in ascending order,
// each once, as the loop search passes them.
class ScanGrid {
 public:
  explicit ScanGrid(double cell) : cell_(cell) {}
  void add(std::size_t j, const Vec2& p) {
    if (positions_.size() <= j) positions_.resize(j + 1, Vec2::Zero());
    positions_[j] = p;
    cells_[key(index(p.x()), index(p.y()))].push_back(j);
  }
  // The scans j <= last within `radius` of p as (distance, j), sorted.
  std::vector<std::pair<double, std::size_t>> within(const Vec2& p, double radius, std::size_t last) const {
    std::vector<std::pair<double, std::size_t>> out;
    for (long cx = index(p.x() - radius); cx <= index(p.x() + radius); ++cx)
      for (long cy = index(p.y() - radius); cy <= index(p.y() + radius); ++cy) {
        const auto it = cells_.find(key(cx, cy));
        if (it == cells_.end()) continue;
        for (std::size_t j : it->second) {
          if (j > last) break;  // ascending within a cell
          const double d = (positions_[j] - p).norm();
          if (d < radius) out.emplace_back(d, j);
        }
      }
    std::sort(out.begin(), out.end());
    return out;
  }

 private:
  long index(double v) const { return static_cast<long>(std::floor(v / cell_)); }
  static std::int64_t key(long cx, long cy) {
    return static_cast<std::int64_t>((static_cast<std::uint64_t>(cx) << 32) ^ (static_cast<std::uint64_t>(cy) & 0xffffffffu));
  }
  double cell_;
  std::vector<Vec2> positions_;
  std::unordered_map<std::int64_t, std::vector<std::size_t>> cells_;
};

Eigen::Matrix3d diagonal(double sigma_translation, double sigma_rotation) {
  return Eigen::Vector3d(sigma_translation * sigma_translation, sigma_translation * sigma_translation,
                         sigma_rotation * sigma_rotation)
      .asDiagonal();
}

class LoopFinder {
 public:
  LoopFinder(const LoopClosureInput& in, const std::vector<Pose2>& poses, const Matcher& matcher,
             const LoopClosureOptions& o, const PointMapOptions& pmo, const PointMatchOptions& pmatch, int threads,
             bool estimate_closed)
      : in_(in), poses_(poses), matcher_(matcher), o_(o), pmo_(pmo), pmatch_(pmatch), threads_(threads),
        estimate_closed_(estimate_closed), n_(poses.size()), path_(n_, 0.0), search_(poses),
        grid_(std::max(1.0, o.radius)) {
    for (std::size_t k = 1; k < n_; ++k)
      path_[k] = path_[k - 1] + (poses_[k].translation() - poses_[k - 1].translation()).norm();
  }

  // The loop ends find() visits.
  std::size_t ends() const { return n_ > o_.min_gap ? (n_ - o_.min_gap + o_.stride - 1) / o_.stride : 0; }

  // `seconds[k]` gains the time spent on loop end k.
  std::vector<CovarianceEdge> find(bool relocalize_too, std::size_t& tried, std::size_t& relocalized,
                                   const std::function<void()>& step, std::vector<double>& seconds,
                                   std::vector<LoopEndWork>& work) {
    std::vector<CovarianceEdge> loops;
    std::size_t placed = 0, indexed = 0;  // scans with their search pose; of them, in the grid
    for (std::size_t k = o_.min_gap; k < n_; k += o_.stride) {
      work_ = &work[k];
      const auto t0 = std::chrono::steady_clock::now();
      // The scans up to k at the estimate as the loops found so far correct it (track_loops), the
      // old ones in the grid.
      for (; placed <= k; ++placed) search_[placed] = correction_ * poses_[placed];
      for (; indexed <= k - o_.min_gap; ++indexed) grid_.add(indexed, search_[indexed].translation());
      const std::size_t before = loops.size();
      best_.reset();
      near(k, loops, tried);
      const auto t1 = std::chrono::steady_clock::now();
      work_->near_seconds += std::chrono::duration<double>(t1 - t0).count();
      if (relocalize_too && loops.size() == before && o_.relocalize_stride > 0 && (k / o_.stride) % o_.relocalize_stride == 0)
        relocalize(k, loops, tried, relocalized);
      if (best_ && o_.track_loops) {
        // The estimate from here on, moved rigidly to where the most convincing loop of this end puts
        // scan k: the drift since is only what the path has gathered after the loop.
        correction_ = (search_[best_->first] * best_->second.T) * poses_[k].inverse();
        search_[k] = correction_ * poses_[k];
        corrected_at_ = k;
      }
      seconds[k] += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (step) step();
    }
    return loops;
  }

 private:
  // The segments of scans first..last in the frame of scan `centre`, with that scan's free space.
  PartialMap segmentsAround(std::size_t centre, std::size_t first, std::size_t last) const {
    PartialMap m;
    m.free_space = in_.maps[centre].free_space;
    const Pose2 to_centre = poses_[centre].inverse();
    for (std::size_t j = first; j <= last; ++j) {
      const Pose2 T = to_centre * poses_[j];
      for (const Segment& s : in_.maps[j].segments) m.segments.push_back(s.transformed(T));
    }
    return m;
  }

  struct Verified {
    Pose2 T;
    std::size_t inliers = 0;
    Eigen::Matrix3d hessian;
    bool marginal = false;  // passed only the marginal bounds (LoopClosureOptions::marginal_*)
  };
  // Refines T_jk (scan k in scan j's frame) on the returns around j; the refined pose when it passes
  // the checks, or the marginal ones.
  std::optional<Verified> verify(std::size_t j, std::size_t k, const Pose2& T0) const {
    const std::size_t first = j >= o_.submap_half ? j - o_.submap_half : 0;
    const std::size_t last = std::min(n_ - 1, j + o_.submap_half);
    const Pose2 to_j = poses_[j].inverse();
    ++work_->verifications;
    const PointMatchResult pm = matchScanToMap(pointsAround(j, first, last), in_.points[k], T0, pmatch_);
    if (!pm.ok || pm.inlier_fraction < std::min(o_.min_point_inliers, o_.marginal_min_point_inliers)) return std::nullopt;
    const PoseError shift = poseError(T0, pm.T_map_scan);
    if (shift.trans > o_.max_refine_shift || shift.rot > o_.max_refine_shift / 10) return std::nullopt;
    // Returns in space the older scans saw empty: an aliased corridor matches its walls, but the new
    // scan then sees through where an old one saw a wall, or the other way round.
    std::size_t conflict = 0;
    std::vector<Pose2> to_scan;
    for (std::size_t i = first; i <= last; ++i) to_scan.push_back((to_j * poses_[i]).inverse() * pm.T_map_scan);
    for (const Vec2& p : in_.points[k].points) {
      bool inside = false;
      for (std::size_t i = first; i <= last && !inside; ++i)
        inside = in_.maps[i].free_space.contains(to_scan[i - first].apply(p), o_.free_margin);
      conflict += inside;
    }
    const double conflict_fraction =
        static_cast<double>(conflict) / static_cast<double>(std::max<std::size_t>(1, in_.points[k].size()));
    const LoopEvidence evidence = judgeLoopEvidence(pm.inlier_fraction, conflict_fraction, o_);
    if (evidence == LoopEvidence::rejected) return std::nullopt;
    return Verified{pm.T_map_scan, pm.inliers, pm.hessian, evidence == LoopEvidence::marginal};
  }

  bool admissible(std::size_t j, std::size_t k, const Verified& v) const {
    return admitLoop(v.marginal ? LoopEvidence::marginal : LoopEvidence::confident, estimate_closed_,
                     poseError(poses_[j].inverse() * poses_[k], v.T), o_);
  }

  // The returns of scans first..last in the frame of scan j, built once for the loop ends that look
  // at the same older scan (most do, a few scans in a row).
  const PointMap& pointsAround(std::size_t j, std::size_t first, std::size_t last) const {
    for (const auto& [centre, map] : cache_)
      if (centre == j) return *map;
    const Pose2 to_j = poses_[j].inverse();
    ++work_->point_maps;
    std::vector<ScanPoints> around;
    for (std::size_t i = first; i <= last; ++i) around.push_back(in_.points[i].transformed(to_j * poses_[i]));
    if (cache_.size() >= kCached) cache_.pop_front();
    cache_.emplace_back(j, std::make_unique<PointMap>(around, pmo_));
    return *cache_.back().second;
  }

  bool plausible(std::size_t j, std::size_t k, const Pose2& T_jk) const {
    const PoseError c = poseError(poses_[j].inverse() * poses_[k], T_jk);
    return c.trans <= o_.max_correction + o_.drift_per_metre * (path_[k] - path_[j]);
  }

  CovarianceEdge edge(std::size_t j, std::size_t k, const Verified& v) const {
    CovarianceEdge e;
    e.from = j, e.to = k, e.T_from_to = v.T, e.loop = true;
    e.covariance = o_.covariance_from_points
                       ? registrationCovariance(v.hessian, v.T, o_.point_sigma, o_.min_sigma_translation,
                                                o_.min_sigma_rotation, o_.max_sigma_translation, o_.max_sigma_rotation)
                       : diagonal(o_.loop_sigma_translation, o_.loop_sigma_rotation);
    return e;
  }

  void near(std::size_t k, std::vector<CovarianceEdge>& loops, std::size_t& tried) {
    // The nearest older scans, at least min_gap apart from each other too.
    const std::vector<std::pair<double, std::size_t>> close = grid_.within(search_[k].translation(), o_.radius, k - o_.min_gap);
    std::vector<std::size_t> chosen;
    for (const auto& [d, j] : close) {
      bool apart = true;
      for (std::size_t c : chosen) apart = apart && (j > c ? j - c : c - j) >= o_.min_gap;
      if (apart) chosen.push_back(j);
      if (chosen.size() >= o_.candidates) break;
    }
    for (std::size_t j : chosen) {
      ++tried;
      Prior p;
      p.T_1_2 = search_[j].inverse() * search_[k];
      p.max_translation = o_.gate_translation;
      p.max_rotation = degToRad(o_.gate_rotation_deg);
      const PartialMap around = segmentsAround(j, j >= 2 ? j - 2 : 0, std::min(n_ - 1, j + 2));
      ++work_->matches;
      const MatchResult m = matcher_.match(around, in_.maps[k], p);
      // From the segment match and from the estimate itself; the one more returns agree with.
      std::optional<Verified> best;
      if (m.found) best = verify(j, k, m.T_1_2);
      const PoseError apart = poseError(m.T_1_2, p.T_1_2);
      if (!m.found || apart.trans > 0.01 || apart.rot > 0.002)
        if (const auto from_estimate = verify(j, k, p.T_1_2);
            from_estimate && (!best || (best->marginal && !from_estimate->marginal) ||
                              (best->marginal == from_estimate->marginal && from_estimate->inliers > best->inliers)))
          best = from_estimate;
      if (best && admissible(j, k, *best) && plausible(j, k, best->T)) accept(j, k, *best, loops);
    }
  }

  // Adds the loop j -> k and keeps the most convincing confident one of the end (track_loops).
  void accept(std::size_t j, std::size_t k, const Verified& v, std::vector<CovarianceEdge>& loops) {
    loops.push_back(edge(j, k, v));
    if (!v.marginal && (!best_ || v.inliers > best_->second.inliers)) best_ = std::make_pair(j, v);
  }

  void relocalize(std::size_t k, std::vector<CovarianceEdge>& loops, std::size_t& tried, std::size_t& relocalized) {
    if (k < o_.min_gap) return;
    // The map holds the scans up to the last rebuild point at least min_gap before k.
    const std::size_t end = (k - o_.min_gap) / o_.relocalize_rebuild * o_.relocalize_rebuild;
    if (end < o_.relocalize_rebuild) return;
    // The old map around the estimate (LoopClosureOptions::relocalize_max_gate), of a bounded number
    // of scans: the most recent relocalize_cell_scans of each cell. Rebuilt when the estimate has
    // moved or the old scans have grown by a rebuild step, so each build and each localization cost
    // what a bounded area holds, however long the log and however often the place was visited.
    const Vec2 at = search_[k].translation();
    // The drift since the estimate was last corrected by a loop (track_loops), or since the start.
    const double gate =
        std::min(o_.relocalize_max_gate, o_.max_correction + o_.drift_per_metre * (path_[k] - path_[corrected_at_]));
    const double moved = (at - localizer_centre_).norm();
    if (!localizer_built_ || localizer_end_ != end || moved > o_.relocalize_reuse ||
        (o_.track_loops && moved + gate > localizer_radius_)) {
      const auto build_start = std::chrono::steady_clock::now();
      ++work_->localizer_builds;
      localizer_built_ = true;
      localizer_end_ = end;
      localizer_centre_ = at;
      localizer_radius_ = gate + o_.relocalize_reuse;
      localizer_.reset();
      std::vector<std::size_t> chosen;
      {
        std::unordered_map<std::int64_t, std::vector<std::size_t>> cells;
        for (const auto& dj : grid_.within(at, gate + o_.relocalize_reuse, end)) {
          const Vec2 p = search_[dj.second].translation();
          const auto cx = static_cast<long>(std::floor(p.x() / o_.relocalize_cell));
          const auto cy = static_cast<long>(std::floor(p.y() / o_.relocalize_cell));
          cells[static_cast<std::int64_t>((static_cast<std::uint64_t>(cx) << 32) ^ (static_cast<std::uint64_t>(cy) & 0xffffffffu))]
              .push_back(dj.second);
        }
        for (auto& [key, scans] : cells) {
          std::sort(scans.begin(), scans.end(), std::greater<>());
          for (std::size_t i = 0; i < scans.size() && i < o_.relocalize_cell_scans; ++i) chosen.push_back(scans[i]);
        }
        std::sort(chosen.begin(), chosen.end());  // the map does not depend on the hash order
      }
      std::vector<Segment> world;
      for (std::size_t j : chosen)
        for (const Segment& s : in_.maps[j].segments) world.push_back(s.transformed(search_[j]));
      LocalizerOptions lo = o_.localizer;
      lo.threads = threads_;
      try {
        if (!world.empty()) localizer_ = std::make_unique<VotingLocalizer>(mergeSegments(world), lo);
      } catch (const InvalidArgument&) {
        // No corner in that part of the map: no localizer until the estimate moves or the map grows.
      }
      work_->localizer_scans += chosen.size();
      work_->build_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - build_start).count();
    }
    if (!localizer_) return;
    const std::size_t first = k >= o_.relocalize_half ? k - o_.relocalize_half : 0;
    const PartialMap partial = segmentsAround(k, first, std::min(n_ - 1, k + o_.relocalize_half));
    if (partial.segments.empty()) return;
    ++work_->localizations;
    const auto localize_start = std::chrono::steady_clock::now();
    const LocalizationResult r = localizer_->localize(partial);
    work_->localize_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - localize_start).count();
    if (!r.found) return;
    const auto nearest = grid_.within(r.pose.translation(), o_.relocalize_radius, end);
    if (nearest.empty()) return;
    const std::size_t best_j = nearest.front().second;
    ++tried;
    ++relocalized;
    const auto v = verify(best_j, k, search_[best_j].inverse() * r.pose);
    if (v && admissible(best_j, k, *v) && plausible(best_j, k, v->T)) accept(best_j, k, *v, loops);
  }

  const LoopClosureInput& in_;
  const std::vector<Pose2>& poses_;
  const Matcher& matcher_;
  const LoopClosureOptions& o_;
  const PointMapOptions& pmo_;
  const PointMatchOptions& pmatch_;
  int threads_;
  bool estimate_closed_;  // by an earlier round's loops
  std::size_t n_;
  std::vector<double> path_;  // distance travelled up to each scan, on the estimate
  // Where the loop search looks for scan k: the estimate, moved by the loops found before k
  // (LoopClosureOptions::track_loops); the grid holds the old scans there.
  std::vector<Pose2> search_;
  Pose2 correction_;             // search pose = correction_ * estimate, from the scan find() is at
  std::size_t corrected_at_ = 0;  // the loop end that set it
  std::optional<std::pair<std::size_t, Verified>> best_;  // the end's most convincing confident loop
  ScanGrid grid_;
  std::unique_ptr<VotingLocalizer> localizer_;  // on the old scans around localizer_centre_
  bool localizer_built_ = false;
  std::size_t localizer_end_ = 0;
  Vec2 localizer_centre_ = Vec2::Zero();
  double localizer_radius_ = 0.0;  // the map holds the old scans within this of localizer_centre_
  static constexpr std::size_t kCached = 32;
  mutable std::deque<std::pair<std::size_t, std::unique_ptr<PointMap>>> cache_;
  LoopEndWork* work_ = nullptr;  // the loop end find() is at
};

PoseGraphResult optimizeGraph(const std::vector<CovarianceEdge>& sequential, const std::vector<CovarianceEdge>& loops,
                              const std::vector<Pose2>& poses, const PoseGraphOptions& po) {
  std::vector<CovarianceEdge> edges = sequential;
  edges.insert(edges.end(), loops.begin(), loops.end());
  return optimizePoseGraph(poses, edges, po);
}

std::vector<Pose2> optimize(const std::vector<CovarianceEdge>& sequential, const std::vector<CovarianceEdge>& loops,
                            const std::vector<Pose2>& poses, const PoseGraphOptions& po) {
  return optimizeGraph(sequential, loops, poses, po).poses;
}

}  // namespace

LoopEvidence judgeLoopEvidence(double inlier_fraction, double conflict_fraction, const LoopClosureOptions& o) {
  if (inlier_fraction >= o.min_point_inliers && conflict_fraction <= o.max_free_conflict) return LoopEvidence::confident;
  if (inlier_fraction >= o.marginal_min_point_inliers && conflict_fraction <= o.marginal_max_free_conflict)
    return LoopEvidence::marginal;
  return LoopEvidence::rejected;
}

bool admitLoop(LoopEvidence evidence, bool estimate_closed, const PoseError& disagreement, const LoopClosureOptions& o) {
  switch (evidence) {
    case LoopEvidence::confident:
      return true;
    case LoopEvidence::marginal:
      // The estimate, closed by the confident loops of an earlier round, predicts the loop: it can
      // refine the graph there but not pull it into another basin.
      return estimate_closed && disagreement.trans < o.consistency_translation &&
             disagreement.rot < degToRad(o.consistency_rotation_deg);
    case LoopEvidence::rejected:
      break;
  }
  return false;
}

std::size_t takeAlternatives(const std::vector<std::vector<StepAlternative>>& alternatives, const LoopClosureOptions& o,
                             std::vector<CovarianceEdge>& sequential, const std::vector<CovarianceEdge>& loops,
                             std::vector<Pose2>& poses, int threads) {
  if (o.alternative_cost_ratio <= 0 || loops.empty()) return 0;
  PoseGraphOptions po;
  po.threads = threads;  // 0: all cores, as everywhere
  // The loops' robust scale, as in the last passes of closeLoops: one wrong loop left in the graph
  // then cannot buy a move alone.
  po.loop_loss_scale = 3.0;
  PoseGraphResult current = optimizeGraph(sequential, loops, poses, po);
  const std::size_t steps = std::min(sequential.size() + 1, alternatives.size());
  std::vector<bool> moved(steps, false);  // a step moves once: its alternatives were relative to the first placement
  std::size_t taken = 0;
  for (;;) {
    struct Trial {
      std::size_t k;
      StepAlternative alternative;
      PoseGraphResult result;
    };
    std::vector<Trial> trials;
    for (std::size_t k = 1; k < steps; ++k) {
      if (moved[k]) continue;
      for (const StepAlternative& alternative : alternatives[k]) {
        std::vector<CovarianceEdge> trial = sequential;
        trial[k - 1].T_from_to = alternative.T;
        // From the current estimate, and with the later poses carried along rigidly by the
        // alternative: either can be the nearer basin.
        PoseGraphResult r = optimizeGraph(trial, loops, current.poses, po);
        std::vector<Pose2> carried = current.poses;
        const Pose2 carry = (carried[k - 1] * alternative.T) * carried[k].inverse();
        for (std::size_t i = k; i < carried.size(); ++i) carried[i] = carry * carried[i];
        if (PoseGraphResult c = optimizeGraph(trial, loops, carried, po); c.final_cost < r.final_cost) r = std::move(c);
        if (r.final_cost < o.alternative_cost_ratio * current.final_cost)
          trials.push_back({k, alternative, std::move(r)});
      }
    }
    if (trials.empty()) break;
    std::optional<Trial> best;
    double lowest = trials.front().result.final_cost;
    for (const Trial& t : trials) lowest = std::min(lowest, t.result.final_cost);
    // Among the ties the earliest step: an alias corrupts the submaps the steps after it are placed
    // on, so they offer the same displacement as their alternative; only the first of them explains
    // all the others.
    for (Trial& t : trials)
      if (t.result.final_cost <= lowest * (1 + o.alternative_cost_tie)) {
        best = std::move(t);
        break;
      }
    sequential[best->k - 1].T_from_to = best->alternative.T;
    moved[best->k] = true;
    current = std::move(best->result);
    ++taken;
  }
  if (taken) poses = current.poses;
  return taken;
}

LoopClosureResult closeLoops(const LoopClosureInput& in, std::vector<Pose2> poses, const Matcher& matcher,
                             const LoopClosureOptions& o, const PointMapOptions& pmo,
                             const PointMatchOptions& pmatch, int threads, const LoopProgress& progress) {
  o.validate();
  LoopClosureResult out;
  const std::size_t n = poses.size();
  out.poses = poses;
  out.end_seconds.assign(n, 0.0);
  out.end_work.assign(n, LoopEndWork{});
  if (n < o.min_gap + 2) return out;
  // The sequential edges, as integrated: a fallback is a guess and weighs less.
  std::vector<CovarianceEdge> sequential;
  for (std::size_t k = 1; k < n; ++k) {
    CovarianceEdge e;
    e.from = k - 1, e.to = k;
    e.T_from_to = poses[k - 1].inverse() * poses[k];
    if (in.fallback[k])
      e.covariance = diagonal(o.fallback_sigma_translation, o.fallback_sigma_rotation);
    else if (o.covariance_from_points && !in.step_hessian[k].isZero())
      e.covariance = registrationCovariance(in.step_hessian[k], e.T_from_to, o.point_sigma, o.min_sigma_translation,
                                            o.min_sigma_rotation, o.max_sigma_translation, o.max_sigma_rotation);
    else
      e.covariance = diagonal(o.sequential_sigma_translation, o.sequential_sigma_rotation);
    sequential.push_back(e);
  }
  std::size_t done = 0;  // loop ends visited, all rounds
  for (int round = 0; round < o.rounds; ++round) {
    LoopFinder finder(in, poses, matcher, o, pmo, pmatch, threads, round > 0 && !out.loop_edges.empty());
    const std::size_t total = done + finder.ends();
    const auto step = [&] {
      if (progress) progress(++done, total);
    };
    // Relocalization finds the loops the drift hid; once they have pulled the estimate together, the
    // later rounds find the rest near it.
    std::vector<CovarianceEdge> loops = finder.find(round == 0, out.tried, out.relocalized, step, out.end_seconds, out.end_work);
    const auto graph_start = std::chrono::steady_clock::now();
    // Optimize, then drop the loops the optimized graph disagrees with (wrong loops that looked
    // right on their own: a corridor matched one door further), and optimize again without them.
    PoseGraphOptions po;
    po.threads = threads;  // 0: all cores, as everywhere
    std::vector<Pose2> optimized = poses;
    bool stable = false;
    for (int pass = 0; pass < 4 && !loops.empty() && !stable; ++pass) {
      // Graduated: a robust loss from the start would treat the large corrections a long loop
      // needs as outliers; the first pass lets every loop pull, the consistency check then judges.
      po.loop_loss_scale = pass == 0 ? 100.0 : 3.0;
      optimized = optimize(sequential, loops, poses, po);
      std::vector<CovarianceEdge> kept;
      for (const CovarianceEdge& e : loops) {
        const PoseError d = poseError(optimized[e.from].inverse() * optimized[e.to], e.T_from_to);
        if (d.trans < o.consistency_translation && d.rot < degToRad(o.consistency_rotation_deg)) kept.push_back(e);
      }
      stable = kept.size() == loops.size();
      loops = std::move(kept);
    }
    // The last pass dropped loops: the estimate must not keep their pull.
    if (!stable && !loops.empty()) optimized = optimize(sequential, loops, poses, po);
    out.graph_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - graph_start).count();
    if (loops.empty()) break;  // the previous round's estimate and loops stand
    out.loop_edges = loops;
    poses = optimized;
  }
  const auto alternatives_start = std::chrono::steady_clock::now();
  if (in.alternatives) out.alternatives_taken = takeAlternatives(*in.alternatives, o, sequential, out.loop_edges, poses, threads);
  out.graph_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - alternatives_start).count();
  if (progress) progress(done, done);
  out.poses = poses;
  return out;
}

}  // namespace selfloc
