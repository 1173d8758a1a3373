#include "engine/matching/matcher.h"

#include <algorithm>
#include <array>
#include <random>
#include <sstream>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/partitioner.h>

#include "engine/error.h"

namespace selfloc {

Method Method::parse(const std::string& text) {
  Method m;
  m.generators.clear();
  std::stringstream ss(text);
  std::string part;
  while (std::getline(ss, part, '+')) {
    const Generator g = parseGenerator(part);
    if (std::find(m.generators.begin(), m.generators.end(), g) == m.generators.end())
      m.generators.push_back(g);
  }
  if (m.generators.empty()) throw InvalidArgument("empty method name");
  return m;
}

std::string Method::name() const {
  std::string out;
  for (Generator g : generators) {
    if (!out.empty()) out += '+';
    out += generatorName(g);
  }
  return out;
}

void MatcherOptions::validate() const {
  if (method.generators.empty()) throw InvalidArgument("matcher method has no generator");
  corners.validate();
  generators.validate();
  test.validate();
  final_test.validate();
  refine.validate();
  point_refinement.validate();
  prior_free_polish.validate();
  if (refine_top < 1) throw InvalidArgument("refine_top must be >= 1");
  if (prefilter_segments > 0 && prefilter_keep < 1)
    throw InvalidArgument("prefilter_keep must be >= 1 when screening");
  if (!(refine_min_eigen_ratio >= 0 && refine_min_eigen_ratio < 1))
    throw InvalidArgument("refine_min_eigen_ratio must be in [0, 1)");
  if (!(point_score_weight >= 0)) throw InvalidArgument("point_score_weight must be >= 0");
  if (!(point_score_distance > 0)) throw InvalidArgument("point_score_distance must be > 0");
  if (!(point_score_gate >= 0)) throw InvalidArgument("point_score_gate must be >= 0");
  if (!(point_conflict_weight >= 0)) throw InvalidArgument("point_conflict_weight must be >= 0");
  if (point_conflict_stride < 1) throw InvalidArgument("point_conflict_stride must be >= 1");
  if (!(segment_end_point_weight >= 0))
    throw InvalidArgument("segment_end_point_weight must be >= 0");
  if (segment_end_point_stride < 1) throw InvalidArgument("segment_end_point_stride must be >= 1");
  point_vote_search.validate();
  if (point_vote_stride < 1) throw InvalidArgument("point_vote_stride must be >= 1");
  if (!(point_vote_bin > 0)) throw InvalidArgument("point_vote_bin must be > 0");
  if (!(point_vote_below >= 0) || !(point_vote_ambiguity >= 0))
    throw InvalidArgument("point_vote_below and point_vote_ambiguity must be >= 0");
  if (threads < 0) throw InvalidArgument("threads must be >= 0");
}

namespace {

bool better(const ScoredCandidate& a, const ScoredCandidate& b) {
  return a.measure > b.measure || (a.measure == b.measure && a.index < b.index);
}

// Keeps the best `top` of `v` under `better` (a total order, so the result does not depend on how the
// candidates were split among threads).
void keepTop(std::vector<ScoredCandidate>& v, std::size_t top) {
  if (v.size() > top) {
    std::nth_element(v.begin(), v.begin() + top, v.end(), better);
    v.resize(top);
  }
  std::sort(v.begin(), v.end(), better);
}

std::vector<ScoredCandidate> scoreRange(const SegmentIndex& index, const std::vector<Segment>& m2,
                                        std::span<const Candidate> candidates,
                                        const MatchTestOptions& test, std::size_t top,
                                        std::size_t begin, std::size_t end,
                                        EvaluationScratch& scratch) {
  std::vector<ScoredCandidate> best;
  best.reserve(2 * top + 1);
  for (std::size_t i = begin; i < end; ++i) {
    const double m = measureTransform(index, m2, candidates[i].T_1_2, test, scratch);
    if (m <= 0) continue;
    best.push_back({m, i});
    if (best.size() >= 2 * top) keepTop(best, top);
  }
  keepTop(best, top);
  return best;
}

// Poses on a regular grid around the prior (the prior itself excluded), nearest first: ties in the
// measure go to the lower index, and where the scene leaves a direction unconstrained (a corridor)
// the prior is the best guess along it.
void appendPriorGrid(const Prior& p, std::vector<Candidate>& out) {
  const int nt = p.grid_translation_step > 0 ? static_cast<int>(p.grid_translation / p.grid_translation_step + 1e-9) : 0;
  const int nr = p.grid_rotation_step > 0 ? static_cast<int>(p.grid_rotation / p.grid_rotation_step + 1e-9) : 0;
  std::vector<std::array<int, 3>> grid;
  for (int a = -nr; a <= nr; ++a)
    for (int y = -nt; y <= nt; ++y)
      for (int x = -nt; x <= nt; ++x)
        if (x || y || a) grid.push_back({x, y, a});
  std::stable_sort(grid.begin(), grid.end(), [](const auto& u, const auto& v) {
    return u[0] * u[0] + u[1] * u[1] + u[2] * u[2] < v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
  });
  for (const auto& [x, y, a] : grid)
    out.push_back({p.T_1_2 * Pose2(x * p.grid_translation_step, y * p.grid_translation_step,
                                   a * p.grid_rotation_step),
                   kPriorCandidate, kPriorCandidate});
}

// The returns of every `stride`-th ray of `free` (the others blanked), for cheap scores on a subsample.
PointSet sampledPoints(const FreeSpace& free, std::size_t stride, double normal_neighbour_distance,
                       double cell) {
  FreeSpace sampled = free;
  for (std::size_t k = 0; k < sampled.range.size(); ++k)
    if (k % stride != 0) sampled.range[k] = 0.0f;
  return PointSet(sampled, normal_neighbour_distance, cell);
}

bool near(const Pose2& a, const Pose2& b, double dt, double dr) {
  return std::hypot(a.x - b.x, a.y - b.y) < dt && std::abs(wrapAngle(a.theta - b.theta)) < dr;
}

// Runs body(begin, end) over [0, n) in `arena`, as one range when the arena has one thread. Each body
// writes only its own slots, so what it computes does not depend on the split.
template <class Body>
void forRanges(tbb::task_arena& arena, std::size_t n, Body&& body) {
  if (arena.max_concurrency() == 1 || n < 2) {
    body(std::size_t{0}, n);
    return;
  }
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1),
                      [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
  });
}

// The starts the point vote proposes for a weak or ambiguous winner (MatcherOptions::point_vote):
// the peaks of a correlative search on the returns of M2 (a subsample) against those of M1 (`a`),
// at the rotations most wall length agrees on and at the winner's heading, best first, at most
// `point_vote_refine` of them; `peaks_found` counts every peak.
std::vector<Pose2> pointVoteStarts(const MatcherOptions& o, const PartialMap& m1,
                                   const PartialMap& m2, const PointSet& a, double cell,
                                   double winner_heading, tbb::task_arena& arena,
                                   std::size_t& peaks_found) {
  const std::size_t stride = o.point_vote_stride;
  const PointSet sub =
      sampledPoints(m2.free_space, stride, o.point_refinement.normal_neighbour_distance, cell);
  std::vector<double> rotations =
      rotationHypotheses(m1.segments, m2.segments, o.segment_end_min_length,
                         o.segment_end_max_segments, o.point_vote_bin, o.point_vote_rotations);
  // The winner's heading too: in a corridor the segments fix the rotation and leave the position
  // along it free, so a weak winner's rotation is often right when its translation is not.
  addRotation(rotations, winner_heading, o.point_vote_bin);
  // The rotations are searched independently: in chunks, concatenated in rotation order.
  const std::size_t chunks =
      std::min(rotations.size(), 2 * static_cast<std::size_t>(arena.max_concurrency()));
  std::vector<std::vector<Candidate>> chunk_peaks(chunks);
  forRanges(arena, chunks, [&](std::size_t begin, std::size_t end) {
    for (std::size_t c = begin; c < end; ++c) {
      const std::vector<double> part(rotations.begin() + static_cast<std::ptrdiff_t>(c * rotations.size() / chunks),
                                     rotations.begin() + static_cast<std::ptrdiff_t>((c + 1) * rotations.size() / chunks));
      std::vector<double> votes;
      pointVoteCandidates(a.points(), sub.points(), part, o.point_vote_search, chunk_peaks[c], votes);
    }
  });
  std::vector<Candidate> peaks;
  for (const auto& part : chunk_peaks) peaks.insert(peaks.end(), part.begin(), part.end());
  // The correlation sees only agreement: a shift that lays a long wall along a long wall gathers
  // many votes even where it puts other returns into space the other scan saw empty. The peaks
  // are ranked by the point part of the refined score instead, on the voting subsample.
  std::vector<std::pair<double, std::size_t>> ranked(peaks.size());  // (-score, peak): ascending = best first
  const SensorReturns returns1 = sensorReturns(m1.free_space, stride);
  const SensorReturns returns2 = sensorReturns(m2.free_space, stride);
  forRanges(arena, peaks.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t k = begin; k < end; ++k) {
      const Pose2& T = peaks[k].T_1_2;
      const double margin = o.free_space_margin;
      const double agree = static_cast<double>(stride * pointInliers(a, sub, T, o.point_score_distance));
      const double contradict =
          static_cast<double>(pointConflict(m1.free_space, returns2, T, margin) +
                              pointConflict(m2.free_space, returns1, T.inverse(), margin));
      ranked[k] = {-(o.point_score_weight * agree - o.point_conflict_weight * contradict), k};
    }
  });
  std::sort(ranked.begin(), ranked.end());
  // Refined on the returns: the segments of such a pair are what misled the corner candidates,
  // and on them a peak a decimetre off slides along its walls. Not deduplicated against the corner
  // and segment-end starts: a start a few decimetres from a peak may have refined into another
  // basin.
  std::vector<Pose2> starts;
  for (std::size_t k = 0; k < std::min(ranked.size(), o.point_vote_refine); ++k)
    starts.push_back(peaks[ranked[k].second].T_1_2);
  peaks_found = peaks.size();
  return starts;
}

// The winner polished on the returns (MatcherOptions::point_refine): kept only within the polish's
// reach of the segment pose (`matched`: there is one) and the prior's gate; with a prior, the prior
// polished competes, by the returns that agree.
Pose2 polishOnPoints(const MatcherOptions& o, const PointSet& a, const PointSet& b,
                     const Pose2& winner, bool matched, const std::optional<Prior>& prior,
                     tbb::task_arena& arena) {
  auto inPrior = [&](const Pose2& T) {
    return !prior || near(T, prior->T_1_2, prior->max_translation, prior->max_rotation);
  };
  // The winner's polish and the prior's are independent: both at once.
  PointRefineResult pr, pp;
  forRanges(arena, 2, [&](std::size_t begin, std::size_t end) {
    for (std::size_t k = begin; k < end; ++k) {
      if (k == 0 && matched)
        pr = refineOnPoints(a, b, winner, prior ? o.point_refinement : o.prior_free_polish);
      if (k == 1 && prior) pp = refineOnPoints(a, b, prior->T_1_2, o.point_refinement);
    }
  });
  Pose2 T = winner;
  if (matched) {
    const double shift = prior ? o.point_refine_max_shift : o.prior_free_polish_max_shift;
    if (pr.ok && inPrior(pr.T_1_2) && near(pr.T_1_2, T, shift, shift / 10)) T = pr.T_1_2;
  }
  if (prior) {
    if (pp.ok && inPrior(pp.T_1_2) &&
        pointInliers(a, b, pp.T_1_2, o.point_inlier_distance) >
            pointInliers(a, b, T, o.point_inlier_distance))
      T = pp.T_1_2;
  }
  return T;
}

}  // namespace

std::vector<ScoredCandidate> evaluateSerial(const SegmentIndex& index, const std::vector<Segment>& m2,
                                            std::span<const Candidate> candidates,
                                            const MatchTestOptions& test, std::size_t top) {
  EvaluationScratch scratch;
  return scoreRange(index, m2, candidates, test, top, 0, candidates.size(), scratch);
}

Matcher::Matcher(MatcherOptions options) : options_(std::move(options)) {
  options_.validate();
  arena_ = options_.threads > 0 ? std::make_unique<tbb::task_arena>(options_.threads)
                                : std::make_unique<tbb::task_arena>();
  scratch_ = std::make_unique<tbb::enumerable_thread_specific<EvaluationScratch>>();
}
Matcher::~Matcher() = default;
Matcher::Matcher(Matcher&&) noexcept = default;
Matcher& Matcher::operator=(Matcher&&) noexcept = default;

int Matcher::threads() const { return arena_->max_concurrency(); }

std::vector<ScoredCandidate> Matcher::evaluate(const SegmentIndex& index,
                                               const std::vector<Segment>& m2,
                                               std::span<const Candidate> candidates,
                                               std::size_t top) const {
  if (threads() == 1) return evaluateSerial(index, m2, candidates, options_.test, top);
  // Two fixed chunks per thread, each keeping its own top list, merged by the reduction: with a
  // small grain the per-chunk allocations and merges cost a noticeable share of the work on the few
  // hundred candidates of one scan pair. The merge is a total order, so the result is the serial one
  // whatever the split.
  auto& scratch = *scratch_;
  const std::size_t n = candidates.size();
  const std::size_t chunks = std::min<std::size_t>(n, 2 * static_cast<std::size_t>(threads()));
  std::vector<ScoredCandidate> result;
  arena_->execute([&] {
    result = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, chunks, 1), std::vector<ScoredCandidate>{},
        [&](const tbb::blocked_range<std::size_t>& r, std::vector<ScoredCandidate> acc) {
          auto part = scoreRange(index, m2, candidates, options_.test, top, r.begin() * n / chunks,
                                 r.end() * n / chunks, scratch.local());
          acc.insert(acc.end(), part.begin(), part.end());
          keepTop(acc, top);
          return acc;
        },
        [&](std::vector<ScoredCandidate> a, const std::vector<ScoredCandidate>& b) {
          a.insert(a.end(), b.begin(), b.end());
          keepTop(a, top);
          return a;
        },
        tbb::simple_partitioner());
  });
  return result;
}

MatchResult Matcher::match(const PartialMap& m1, const PartialMap& m2,
                           const std::optional<Prior>& prior) const {
  MatchResult result;
  result.T_1_2 = prior ? prior->T_1_2 : Pose2();
  const auto& s1 = m1.segments;
  const auto& s2 = m2.segments;
  const double shorter = std::min(m1.totalLength(), m2.totalLength());
  if (s1.empty() || s2.empty()) return result;

  const SegmentIndex index(s1, std::max(options_.test.max_distance, options_.refine.test.max_distance));
  const std::size_t pool_top = 8 * options_.refine_top;

  // Without a prior, many candidates are first screened on M2's longest segments (see
  // prefilter_segments): the full measure then runs on the best few only. Both passes are
  // Matcher::evaluate, a total order, so the result does not depend on the thread count.
  std::vector<Segment> screen;
  if (!prior && options_.prefilter_segments > 0 && s2.size() > options_.prefilter_segments) {
    std::vector<std::size_t> order(s2.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return s2[a].length() > s2[b].length(); });
    order.resize(options_.prefilter_segments);
    std::sort(order.begin(), order.end());
    for (std::size_t k : order) screen.push_back(s2[k]);
  }
  auto rank = [&](std::span<const Candidate> stage) {
    if (screen.empty() || stage.size() <= options_.prefilter_keep)
      return evaluate(index, s2, stage, pool_top);
    const std::vector<ScoredCandidate> kept =
        evaluate(index, screen, stage, options_.prefilter_keep);
    std::vector<Candidate> subset;
    subset.reserve(kept.size());
    for (const auto& sc : kept) subset.push_back(stage[sc.index]);
    std::vector<ScoredCandidate> full = evaluate(index, s2, subset, pool_top);
    for (auto& sc : full) sc.index = kept[sc.index].index;
    // Back to (measure desc, index asc) in the stage's own indices.
    keepTop(full, pool_top);
    return full;
  };

  std::vector<Candidate> candidates;
  if (prior) {
    candidates.push_back({prior->T_1_2, kPriorCandidate, kPriorCandidate});
    appendPriorGrid(*prior, candidates);
  }
  auto addCorners = [&](const std::vector<Corner>& c1, const std::vector<Corner>& c2) {
    result.corners1 += c1.size();
    result.corners2 += c2.size();
    const std::size_t before = candidates.size();
    pairCorners(c1, c2, options_.generators.amplitude_tolerance, candidates);
    if (prior) {
      auto keep = [&](const Candidate& c) {
        return c.corner1 == kPriorCandidate || near(c.T_1_2, prior->T_1_2, prior->max_translation, prior->max_rotation);
      };
      candidates.erase(std::stable_partition(candidates.begin() + before, candidates.end(), keep),
                       candidates.end());
    }
  };

  // Deterministic generators contribute one corner list each (merged so a corner found by two
  // generators is tried once).
  std::vector<std::vector<Corner>> lists1, lists2;
  bool random = false;
  for (Generator g : options_.method.generators) {
    switch (g) {
      case Generator::Successive:
        lists1.push_back(successiveCorners(s1, options_.corners));
        lists2.push_back(successiveCorners(s2, options_.corners));
        break;
      case Generator::Perpendicular:
        lists1.push_back(perpendicularGeneratorCorners(s1, options_.corners, options_.generators));
        lists2.push_back(perpendicularGeneratorCorners(s2, options_.corners, options_.generators));
        break;
      case Generator::All:
        lists1.push_back(allCorners(s1, options_.corners));
        lists2.push_back(allCorners(s2, options_.corners));
        break;
      case Generator::Random:
        random = true;
        break;
    }
  }
  if (!lists1.empty())
    addCorners(strongestCorners(mergeCorners(lists1), options_.max_corners),
               strongestCorners(mergeCorners(lists2), options_.max_corners));
  if (!prior && options_.segment_ends)
    pairSegmentEnds(s1, s2, options_.segment_end_min_length, options_.segment_end_max_segments,
                    candidates);
  std::vector<ScoredCandidate> best = rank(candidates);
  result.candidates_evaluated = candidates.size();

  // Random picks among the longest segments, widening the pool to shorter segments until the best match
  // is good enough or every segment is in the pool.
  if (random) {
    std::mt19937 rng(options_.random_seed);
    const std::size_t largest = std::max(s1.size(), s2.size());
    for (std::size_t pool = options_.generators.random_initial_pool;; pool *= 2) {
      const std::size_t start = candidates.size();
      addCorners(randomGeneratorCorners(s1, pool, options_.corners, options_.generators, rng),
                 randomGeneratorCorners(s2, pool, options_.corners, options_.generators, rng));
      const std::span<const Candidate> stage(candidates.data() + start, candidates.size() - start);
      auto scored = rank(stage);
      for (auto& s : scored) s.index += start;
      best.insert(best.end(), scored.begin(), scored.end());
      keepTop(best, pool_top);
      result.candidates_evaluated += stage.size();
      const bool good = !best.empty() && best.front().measure >= options_.random_good_fraction * shorter;
      if (good || pool >= largest) break;
    }
  }
  result.candidates_generated = candidates.size();
  if (best.empty() && !(prior && options_.point_refine)) return result;

  // The raw points behind the maps, for the prior-free score and the polish.
  const bool points = !m1.free_space.empty() && !m2.free_space.empty();
  const bool point_score =
      points && !prior && (options_.point_score_weight > 0 || options_.point_conflict_weight > 0);
  const PointRefineOptions& po = options_.point_refinement;
  const double cell =
      std::max({po.max_distance_start, prior ? 0.0 : options_.prior_free_polish.max_distance_start,
                options_.point_inlier_distance, options_.point_score_distance,
                options_.point_score_gate});
  std::optional<PointSet> pa, pb;
  const bool end_points =
      points && !prior && options_.segment_ends && options_.segment_end_point_weight > 0;
  if (points && (point_score || end_points || options_.point_refine)) {
    pa.emplace(m1.free_space, po.normal_neighbour_distance, cell);
    pb.emplace(m2.free_space, po.normal_neighbour_distance, cell);
  }

  // Segment-end candidates are ranked on the returns too (segment_end_point_weight), on a subsample
  // of M2's rays.
  if (end_points) {
    const std::size_t stride = options_.segment_end_point_stride;
    const PointSet sub = sampledPoints(m2.free_space, stride, po.normal_neighbour_distance, cell);
    bool changed = false;
    for (auto& sc : best)
      if (candidates[sc.index].corner1 == kSegmentEndCandidate) {
        sc.measure += options_.segment_end_point_weight * static_cast<double>(stride) *
                      static_cast<double>(pointInliers(*pa, sub, candidates[sc.index].T_1_2,
                                                       options_.point_score_distance));
        changed = true;
      }
    if (changed) std::sort(best.begin(), best.end(), better);
  }

  // Non-maximum suppression: many corner pairs vote for the same solution; refine distinct ones
  // only: the best `refine_top` among the corner (and prior) candidates, then the best
  // `segment_end_refine` segment-end ones not already near one of those.
  std::vector<std::size_t> distinct;
  auto pick = [&](bool ends, std::size_t limit) {
    std::size_t picked = 0;
    for (const auto& sc : best) {
      if (picked >= limit) break;
      if ((candidates[sc.index].corner1 == kSegmentEndCandidate) != ends) continue;
      const Pose2& T = candidates[sc.index].T_1_2;
      bool dup = false;
      for (std::size_t k : distinct)
        dup = dup || near(T, candidates[k].T_1_2, options_.nms_translation, options_.nms_rotation);
      if (!dup) distinct.push_back(sc.index), ++picked;
    }
  };
  pick(false, options_.refine_top);
  if (!prior && options_.segment_ends) pick(true, options_.segment_end_refine);

  RefineOptions refine = options_.refine;
  if (!prior) refine.min_eigen_ratio = options_.refine_min_eigen_ratio;
  // The returns the prior-free score counts in the other scan's free space, sampled once for all
  // the candidates it scores.
  SensorReturns conflict1, conflict2;
  if (point_score) {
    conflict1 = sensorReturns(m1.free_space, options_.point_conflict_stride);
    conflict2 = sensorReturns(m2.free_space, options_.point_conflict_stride);
  }
  double best_score = -1e300, best_measure = 0;
  struct Refined {
    Pose2 T;
    double measure = 0, conflict = 0, score = 0;
  };
  // Refines T0 on the segments (or, `on_points`, on the returns) and scores it.
  auto refineAndScore = [&](const Pose2& T0, bool on_points, EvaluationScratch& scratch) {
    Refined r;
    if (on_points) {
      const PointRefineResult pr = refineOnPoints(*pa, *pb, T0, po);
      r.T = pr.ok ? pr.T_1_2 : T0;
    } else {
      r.T = refineTransform(index, s2, T0, refine, scratch).T_1_2;
    }
    if (prior && !near(r.T, prior->T_1_2, prior->max_translation, prior->max_rotation)) r.T = T0;
    const Pose2& T = r.T;
    r.measure = measureTransform(index, s2, T, options_.final_test, scratch);
    r.conflict =
        freeSpaceConflict(m1.free_space, s2, T, options_.free_space_margin, options_.free_space_step) +
        freeSpaceConflict(m2.free_space, s1, T.inverse(), options_.free_space_margin,
                          options_.free_space_step);
    r.score = r.measure - options_.free_space_weight * r.conflict;
    if (point_score) {
      const std::size_t agree =
          options_.point_score_gate > 0
              ? surfaceInliers(*pa, *pb, T, options_.point_score_gate, options_.point_score_distance)
              : pointInliers(*pa, *pb, T, options_.point_score_distance);
      r.score += options_.point_score_weight * static_cast<double>(agree);
      const double margin = options_.free_space_margin;
      r.score -= options_.point_conflict_weight *
                 static_cast<double>(pointConflict(m1.free_space, conflict2, T, margin) +
                                     pointConflict(m2.free_space, conflict1, T.inverse(), margin));
    }
    if (prior) {
      const PoseError d = poseError(prior->T_1_2, T);
      r.score -= prior->weight * (d.trans + d.rot);
    }
    return r;
  };
  // The starts are refined independently, in the matcher's arena, and folded in start order: the
  // winner (the first best score) is the serial one at every thread count. Refining the few distinct
  // starts is most of a match's time after the evaluation, so running it serially kept a whole `pairs`
  // run near 1.1x at 2 threads (docs/bench.md).
  std::vector<std::pair<double, Pose2>> scored;  // every refined candidate: score, pose
  auto consider = [&](const std::vector<Pose2>& starts, bool on_points) {
    std::vector<Refined> refined(starts.size());
    auto run = [&](std::size_t begin, std::size_t end, EvaluationScratch& scratch) {
      for (std::size_t k = begin; k < end; ++k) refined[k] = refineAndScore(starts[k], on_points, scratch);
    };
    forRanges(*arena_, starts.size(),
              [&](std::size_t begin, std::size_t end) { run(begin, end, scratch_->local()); });
    for (const Refined& r : refined) {
      ++result.candidates_refined;
      scored.push_back({r.score, r.T});
      if (r.score > best_score)
        best_score = r.score, best_measure = r.measure, result.T_1_2 = r.T, result.conflict = r.conflict;
    }
  };
  {
    std::vector<Pose2> starts;
    starts.reserve(distinct.size());
    for (std::size_t k : distinct) starts.push_back(candidates[k].T_1_2);
    consider(starts, false);
  }

  // Weak or ambiguous winners also try the peaks of a correlative search on the returns (point_vote).
  // Both tests are fractions of what a perfect overlap would score (all of the shorter map's length
  // matched, every return of the smaller scan agreeing), free of the scans' scale: the score under
  // one, or a candidate elsewhere (beyond the suppression radius) within a small one of it.
  const auto runnerUp = [&] {
    double r = -1e300;
    for (const auto& [sc, T] : scored)
      if (!near(T, result.T_1_2, options_.nms_translation, options_.nms_rotation)) r = std::max(r, sc);
    return r;
  };
  const double perfect =
      point_score ? shorter + options_.point_score_weight *
                                  static_cast<double>(std::min(pa->size(), pb->size()))
                  : 0.0;
  if (point_score && options_.point_vote &&
      (best_score < options_.point_vote_below * perfect ||
       runnerUp() > best_score - options_.point_vote_ambiguity * perfect)) {
    std::size_t peaks = 0;
    consider(pointVoteStarts(options_, m1, m2, *pa, cell, result.T_1_2.theta, *arena_, peaks), true);
    result.candidates_generated += peaks;
  }
  // Without a segment match, T_1_2 is still the prior (or identity): with a prior, the points alone
  // may find the pose, so the polish runs whenever there is something to start from.
  if (options_.point_refine && (best_measure > 0 || prior) && points) {
    const Pose2 T = polishOnPoints(options_, *pa, *pb, result.T_1_2, best_measure > 0, prior, *arena_);
    if (T.x != result.T_1_2.x || T.y != result.T_1_2.y || T.theta != result.T_1_2.theta) {
      result.T_1_2 = T;
      best_measure = measureTransform(index, s2, T, options_.final_test, scratch_->local());
    }
  }
  result.measure = best_measure;
  result.measure_fraction = shorter > 0 ? best_measure / shorter : 0.0;
  result.found = best_measure > 0;
  return result;
}

}  // namespace selfloc
