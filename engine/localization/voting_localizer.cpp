#include "engine/localization/voting_localizer.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "engine/error.h"
#include "engine/grid/cell_limit.h"

namespace selfloc {

void LocalizerOptions::validate() const {
  map_corners.validate();
  partial_corners.validate();
  refine.validate();
  refine_tight.validate();
  if (!(max_amplitude_difference >= 0)) throw InvalidArgument("max_amplitude_difference must be >= 0");
  if (!(hypothesis_weight > 0)) throw InvalidArgument("hypothesis_weight must be > 0");
  if (!(cell > 0 && sigma > 0 && gaussian_cutoff > 0 && margin >= 0))
    throw InvalidArgument("localizer cell, sigma and gaussian_cutoff must be > 0, margin >= 0");
  if (!(orientation_bin > 0)) throw InvalidArgument("orientation_bin must be > 0");
  if (!(K > 0 && K1 > 0 && K2 > 0)) throw InvalidArgument("eq. 12 constants K, K1, K2 must be > 0");
  if (!(pair_max_angle > 0 && pair_max_distance > 0))
    throw InvalidArgument("pair_max_angle and pair_max_distance must be > 0");
  if (!(coarse_step > 0 && fine_step > 0)) throw InvalidArgument("sample steps must be > 0");
  if (refine_top < 1) throw InvalidArgument("refine_top must be >= 1");
  field.validate();
  if (threads < 0) throw InvalidArgument("threads must be >= 0");
}

long SurfaceGrid::cellOf(const Vec2& p) const {
  const double fx = std::floor((p.x() - origin.x()) / cell);
  const double fy = std::floor((p.y() - origin.y()) / cell);
  if (!(fx >= 0 && fy >= 0 && fx < static_cast<double>(width) && fy < static_cast<double>(height)))
    return -1;
  return static_cast<long>(fy) * width + static_cast<long>(fx);
}

Vec2 SurfaceGrid::center(long index) const {
  return origin + cell * Vec2(static_cast<double>(index % width) + 0.5,
                              static_cast<double>(index / width) + 0.5);
}

std::vector<Hypothesis> cornerHypotheses(const std::vector<Corner>& map_corners,
                                         const std::vector<Corner>& partial_corners,
                                         const LocalizerOptions& options) {
  std::vector<Hypothesis> out;
  const auto byAmplitude = [](const Corner& c, double a) { return c.amplitude < a; };
  for (std::size_t j = 0; j < partial_corners.size(); ++j) {
    const Corner& p = partial_corners[j];
    auto it = std::lower_bound(map_corners.begin(), map_corners.end(),
                               p.amplitude - options.max_amplitude_difference, byAmplitude);
    for (; it != map_corners.end() && it->amplitude <= p.amplitude + options.max_amplitude_difference;
         ++it) {
      // Eq. 11, amplitudes in degrees as in the paper.
      const double diff_deg = radToDeg(std::abs(it->amplitude - p.amplitude));
      out.push_back({cornerTransform(*it, p), options.hypothesis_weight * std::exp(-diff_deg / 180.0),
                     static_cast<int>(it - map_corners.begin()), static_cast<int>(j)});
    }
  }
  return out;
}

Surface sumGaussians(const std::vector<Hypothesis>& hypotheses, const SurfaceGrid& grid,
                     const LocalizerOptions& options) {
  Surface s{grid, std::vector<double>(static_cast<std::size_t>(grid.width * grid.height), 0.0)};
  if (grid.width == 0 || grid.height == 0) return s;
  // "Gaussians are represented in an array": each one centred on its hypothesis' cell, so one kernel
  // of unit height, truncated to a disc, serves every hypothesis (scaled by its weight).
  const long reach = static_cast<long>(std::floor(options.gaussian_cutoff * options.sigma / grid.cell));
  const long side = 2 * reach + 1;
  std::vector<double> kernel(static_cast<std::size_t>(side * side), 0.0);
  for (long dy = -reach; dy <= reach; ++dy)
    for (long dx = -reach; dx <= reach; ++dx) {
      const double d2 = static_cast<double>(dx * dx + dy * dy) * grid.cell * grid.cell;
      if (d2 <= options.gaussian_cutoff * options.gaussian_cutoff * options.sigma * options.sigma)
        kernel[static_cast<std::size_t>((dy + reach) * side + dx + reach)] =
            std::exp(-d2 / (2 * options.sigma * options.sigma));
    }
  // Every Gaussian sits on its hypothesis' cell, so the hypotheses of one cell make one Gaussian as
  // high as their summed weights: the weights are first added per cell (in hypothesis order), then
  // each band of rows adds the kernel of every occupied cell within reach, in row-major order. Cells
  // hold many hypotheses where the partial map fits (that is the peak), and walking the cells in order
  // keeps the band's rows in cache, which is several times faster than adding every hypothesis in
  // hypothesis order and scales better with threads.
  std::vector<long> cell(hypotheses.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, hypotheses.size(), 4096),
                    [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t h = r.begin(); h < r.end(); ++h) cell[h] = grid.cellOf(hypotheses[h].pose.translation());
  });
  std::vector<double> splat(s.value.size(), 0.0);
  for (std::size_t h = 0; h < hypotheses.size(); ++h)
    if (cell[h] >= 0) splat[static_cast<std::size_t>(cell[h])] += hypotheses[h].weight;
  constexpr long kBandRows = 16;
  const long bands = (grid.height + kBandRows - 1) / kBandRows;
  tbb::parallel_for(tbb::blocked_range<long>(0, bands, 1), [&](const tbb::blocked_range<long>& r) {
    for (long b = r.begin(); b < r.end(); ++b) {
      const long row0 = b * kBandRows, row1 = std::min(grid.height, row0 + kBandRows);
      for (long cy = std::max(0L, row0 - reach); cy < std::min(grid.height, row1 + reach); ++cy) {
        const long y0 = std::max(row0, cy - reach), y1 = std::min(row1, cy + reach + 1);
        for (long cx = 0; cx < grid.width; ++cx) {
          const double w = splat[static_cast<std::size_t>(cy * grid.width + cx)];
          if (w == 0.0) continue;
          const long x0 = std::max(0L, cx - reach), x1 = std::min(grid.width - 1, cx + reach);
          for (long y = y0; y < y1; ++y) {
            const double* k = kernel.data() + (y - cy + reach) * side + (x0 - cx + reach);
            double* row = s.value.data() + y * grid.width;
            for (long x = x0; x <= x1; ++x) row[x] += w * *k++;
          }
        }
      }
    }
  });
  return s;
}

std::vector<LocalMaximum> climbToMaxima(const Surface& surface,
                                        const std::vector<Hypothesis>& hypotheses) {
  const SurfaceGrid& g = surface.grid;
  std::vector<long> end(hypotheses.size(), -1);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, hypotheses.size(), 256),
                    [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t h = r.begin(); h < r.end(); ++h) {
      long c = g.cellOf(hypotheses[h].pose.translation());
      if (c < 0) continue;
      for (;;) {
        const long cx = c % g.width, cy = c / g.width;
        long best = c;
        double best_v = surface.value[static_cast<std::size_t>(c)];
        // Neighbours in a fixed order; only a strictly greater value moves, so ties stay put and the
        // climb ends (values strictly increase along it).
        for (long dy = -1; dy <= 1; ++dy)
          for (long dx = -1; dx <= 1; ++dx) {
            const long x = cx + dx, y = cy + dy;
            if ((dx == 0 && dy == 0) || x < 0 || y < 0 || x >= g.width || y >= g.height) continue;
            const long n = y * g.width + x;
            if (surface.value[static_cast<std::size_t>(n)] > best_v)
              best = n, best_v = surface.value[static_cast<std::size_t>(n)];
          }
        if (best == c) break;
        c = best;
      }
      end[h] = c;
    }
  });
  std::vector<std::size_t> order;
  order.reserve(hypotheses.size());
  for (std::size_t h = 0; h < hypotheses.size(); ++h)
    if (end[h] >= 0) order.push_back(h);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return end[a] < end[b] || (end[a] == end[b] && a < b);
  });
  std::vector<LocalMaximum> maxima;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const long c = end[order[k]];
    if (maxima.empty() || maxima.back().cell != c)
      maxima.push_back({c, surface.value[static_cast<std::size_t>(c)], {}});
    maxima.back().members.push_back(order[k]);
  }
  std::sort(maxima.begin(), maxima.end(), [](const LocalMaximum& a, const LocalMaximum& b) {
    return a.height > b.height || (a.height == b.height && a.cell < b.cell);
  });
  return maxima;
}

double segmentVote(const SegmentIndex& map, const std::vector<Segment>& partial,
                   const Pose2& T_map_partial, const LocalizerOptions& o,
                   EvaluationScratch& scratch, std::size_t* pairs) {
  const auto& m1 = map.segments();
  scratch.reset(m1.size());
  double vote = 0.0;
  std::size_t n = 0;
  for (const Segment& seg : partial) {
    const Segment q = seg.transformed(T_map_partial);
    const double lq = q.length();
    const Vec2 mq = q.midpoint();
    const double dq = q.direction();
    map.forEachNear(q, scratch.stamp, scratch.epoch, [&](std::uint32_t i) {
      const Segment& s = m1[i];
      const double angle = directionDifference(s.direction(), dq);
      if (angle >= o.pair_max_angle) return;
      const double ls = s.length();
      if ((s.midpoint() - mq).norm() >= 0.5 * std::max(ls, lq)) return;
      // The maximum distance: of the shorter segment's ends from the longer one's line.
      const Segment& longer = ls >= lq ? s : q;
      const Segment& shorter = ls >= lq ? q : s;
      const Vec2 u = longer.unitDirection();
      const Vec2 nrm(-u.y(), u.x());
      const double dmax = std::max(std::abs(nrm.dot(shorter.a - longer.a)),
                                   std::abs(nrm.dot(shorter.b - longer.a)));
      if (dmax >= o.pair_max_distance) return;
      vote += o.K * std::exp(-radToDeg(angle) / o.K1) * std::exp(-dmax / o.K2);  // eq. 12
      ++n;
    });
  }
  if (pairs) *pairs = n;
  return vote;
}

namespace {

// The corners of a large map: only segments within reach of each other can cross within the
// tolerance of both, so candidates come from a segment index instead of all n^2 pairs. Same corners,
// same order as allCorners.
std::vector<Corner> allCornersNear(const std::vector<Segment>& segments, const CornerOptions& o) {
  const SegmentIndex index(segments, 2 * o.vertex_tolerance + 1e-6, std::max(1.0, 4 * o.vertex_tolerance));
  std::vector<std::uint32_t> stamp(segments.size(), 0), near;
  std::uint32_t epoch = 0;
  std::vector<Corner> out;
  for (int i = 0; i < static_cast<int>(segments.size()); ++i) {
    near.clear();
    index.forEachNear(segments[static_cast<std::size_t>(i)], stamp, epoch, [&](std::uint32_t j) {
      if (static_cast<int>(j) > i) near.push_back(j);
    });
    std::sort(near.begin(), near.end());
    for (std::uint32_t j : near)
      if (auto c = makeCorner(segments, i, static_cast<int>(j), o)) out.push_back(*c);
  }
  return out;
}

}  // namespace

struct VotingLocalizer::Map {
  std::vector<Segment> segments;
  std::vector<Corner> corners;
  SegmentIndex index;
  LikelihoodField coarse_field, field;
  Map(std::vector<Segment> s, const LocalizerOptions& o)
      : segments(std::move(s)),
        corners(allCornersNear(segments, o.map_corners)),
        index(segments, std::max(o.pair_max_distance, o.refine.test.max_distance)),
        coarse_field(segments, o.coarse_field),
        field(segments, o.field) {
    std::stable_sort(corners.begin(), corners.end(),
                     [](const Corner& a, const Corner& b) { return a.amplitude < b.amplitude; });
  }
};

VotingLocalizer::VotingLocalizer(std::vector<Segment> map_segments, LocalizerOptions options)
    : options_(std::move(options)) {
  options_.validate();
  for (const Segment& s : map_segments)
    if (!(std::isfinite(s.a.x()) && std::isfinite(s.a.y()) && std::isfinite(s.b.x()) &&
          std::isfinite(s.b.y())))
      throw InvalidArgument("complete map has a non-finite segment");
  map_ = std::make_unique<const Map>(std::move(map_segments), options_);
  if (map_->corners.empty())
    throw InvalidArgument("complete map has no corner (" + std::to_string(map_->segments.size()) +
                          " segments, none meeting another within " +
                          std::to_string(options_.map_corners.vertex_tolerance) + " m)");
  Vec2 lo = map_->segments.front().a, hi = lo;
  for (const Segment& s : map_->segments)
    for (const Vec2& p : {s.a, s.b}) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  lo.array() -= options_.margin;
  hi.array() += options_.margin;
  checkCells(std::ceil((hi.x() - lo.x()) / options_.cell) + 1, std::ceil((hi.y() - lo.y()) / options_.cell) + 1,
             "complete map too large for a " + std::to_string(options_.cell) + " m voting (Gaussian-sum) array");
  grid_.origin = lo;
  grid_.cell = options_.cell;
  grid_.width = static_cast<long>(std::ceil((hi.x() - lo.x()) / options_.cell)) + 1;
  grid_.height = static_cast<long>(std::ceil((hi.y() - lo.y()) / options_.cell)) + 1;
  arena_ = options_.threads > 0 ? std::make_unique<tbb::task_arena>(options_.threads)
                                : std::make_unique<tbb::task_arena>();
}

VotingLocalizer::~VotingLocalizer() = default;
VotingLocalizer::VotingLocalizer(VotingLocalizer&&) noexcept = default;
VotingLocalizer& VotingLocalizer::operator=(VotingLocalizer&&) noexcept = default;

const std::vector<Segment>& VotingLocalizer::mapSegments() const { return map_->segments; }
const std::vector<Corner>& VotingLocalizer::mapCorners() const { return map_->corners; }
int VotingLocalizer::threads() const { return arena_->max_concurrency(); }

LocalizationResult VotingLocalizer::localize(const PartialMap& partial) const {
  return localize(partial, nullptr);
}

namespace {

// Up to `count` headings of the hypotheses at one maximum: the peaks of their weighted histogram,
// each the weighted circular mean of the members within a bin and a half of the peak, with the
// weighted mean position of those members.
std::vector<Pose2> headingsAt(const LocalMaximum& m, const std::vector<Hypothesis>& hyps,
                              const LocalizerOptions& o) {
  const int bins = std::max(1, static_cast<int>(std::lround(2 * std::numbers::pi / o.orientation_bin)));
  const double width = 2 * std::numbers::pi / bins;
  std::vector<double> hist(static_cast<std::size_t>(bins), 0.0);
  auto binOf = [&](double th) {
    const int b = static_cast<int>(std::floor((th + std::numbers::pi) / width));
    return std::clamp(b, 0, bins - 1);
  };
  for (std::size_t h : m.members) hist[static_cast<std::size_t>(binOf(hyps[h].pose.theta))] += hyps[h].weight;
  std::vector<char> used(m.members.size(), 0);
  std::vector<Pose2> out;
  for (std::size_t k = 0; k < o.orientations_per_maximum; ++k) {
    int best = -1;
    double best_v = 0;
    for (int b = 0; b < bins; ++b) {
      const double v = hist[static_cast<std::size_t>((b + bins - 1) % bins)] +
                       hist[static_cast<std::size_t>(b)] + hist[static_cast<std::size_t>((b + 1) % bins)];
      if (v > best_v) best_v = v, best = b;
    }
    if (best < 0) break;
    const double centre = -std::numbers::pi + (best + 0.5) * width;
    double w = 0, sx = 0, sy = 0, sc = 0, ss = 0;
    for (std::size_t i = 0; i < m.members.size(); ++i) {
      const Hypothesis& h = hyps[m.members[i]];
      if (used[i] || directionDifference(h.pose.theta, centre) > 1.5 * width) continue;
      used[i] = 1;
      w += h.weight, sx += h.weight * h.pose.x, sy += h.weight * h.pose.y;
      sc += h.weight * std::cos(h.pose.theta), ss += h.weight * std::sin(h.pose.theta);
      hist[static_cast<std::size_t>(binOf(h.pose.theta))] -= h.weight;
    }
    if (w <= 0) break;
    out.emplace_back(sx / w, sy / w, std::atan2(ss, sc));
    for (double& v : hist) v = std::max(0.0, v);  // rounding of the subtractions
  }
  return out;
}

// Keeps at most `limit` samples, evenly spread over the list (which runs along the segments).
void thinSamples(DirectedSamples& s, std::size_t limit) {
  if (limit == 0 || s.size() <= limit) return;
  DirectedSamples out;
  for (std::size_t k = 0; k < limit; ++k) {
    const std::size_t i = k * s.size() / limit;
    out.points.push_back(s.points[i]);
    out.directions.push_back(s.directions[i]);
  }
  s = std::move(out);
}

bool betterCandidate(const LocalizationCandidate& a, const LocalizationCandidate& b) {
  if (a.score != b.score) return a.score > b.score;
  if (a.pose.x != b.pose.x) return a.pose.x < b.pose.x;
  if (a.pose.y != b.pose.y) return a.pose.y < b.pose.y;
  return a.pose.theta < b.pose.theta;
}

}  // namespace

LocalizationResult VotingLocalizer::localize(const PartialMap& partial,
                                             std::vector<LocalizationCandidate>* all) const {
  if (partial.segments.empty()) throw InvalidArgument("partial map has no segment to localize");
  LocalizationResult result;
  const std::vector<Corner> pc =
      strongestCorners(allCorners(partial.segments, options_.partial_corners), options_.max_partial_corners);
  result.partial_corners = pc.size();
  std::vector<Hypothesis> hyps = cornerHypotheses(map_->corners, pc, options_);
  // The robot is inside the map: a hypothesis placing it off the array is not one.
  std::erase_if(hyps, [&](const Hypothesis& h) { return grid_.cellOf(h.pose.translation()) < 0; });
  result.hypotheses = hyps.size();
  if (hyps.empty()) return result;

  std::vector<LocalizationCandidate> cands;
  arena_->execute([&] {
    const Surface surface = sumGaussians(hyps, grid_, options_);
    std::vector<LocalMaximum> maxima = climbToMaxima(surface, hyps);
    result.maxima = maxima.size();
    if (options_.max_maxima > 0 && maxima.size() > options_.max_maxima) maxima.resize(options_.max_maxima);
    std::vector<std::pair<std::size_t, Pose2>> starts;  // (maximum, initial pose)
    for (std::size_t k = 0; k < maxima.size(); ++k)
      if (options_.orientations_per_maximum == 0)
        for (std::size_t h : maxima[k].members) starts.emplace_back(k, hyps[h].pose);
      else
        for (const Pose2& p : headingsAt(maxima[k], hyps, options_)) starts.emplace_back(k, p);
    // Rank every start on the likelihood field (cheap: one array read per sample) ...
    // First on a few samples, then on all of them for the starts that scored at least a fraction of
    // the best: a threshold on the whole list, so the outcome does not depend on the work's split.
    DirectedSamples coarse = sampleSegments(partial.segments, options_.coarse_step);
    thinSamples(coarse, options_.max_coarse_samples);
    DirectedSamples screen = coarse;
    thinSamples(screen, options_.screen_samples);
    std::vector<double> coarse_score(starts.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, starts.size(), 64),
                      [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t i = r.begin(); i < r.end(); ++i)
        coarse_score[i] = map_->coarse_field.score(screen, starts[i].second);
    });
    if (screen.size() < coarse.size()) {
      const double bar = options_.screen_fraction * *std::max_element(coarse_score.begin(), coarse_score.end());
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, starts.size(), 16),
                        [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i < r.end(); ++i)
          coarse_score[i] = coarse_score[i] >= bar ? map_->coarse_field.score(coarse, starts[i].second) : -1.0;
      });
    }
    // One start per maximum: its best-scoring heading (starts of a maximum are contiguous).
    std::vector<std::size_t> order;
    for (std::size_t i = 0; i < starts.size(); ++i) {
      if (!order.empty() && starts[order.back()].first == starts[i].first) {
        if (coarse_score[i] > coarse_score[order.back()]) order.back() = i;
      } else {
        order.push_back(i);
      }
    }
    const std::size_t top = std::min(options_.refine_top, order.size());
    std::partial_sort(order.begin(), order.begin() + static_cast<long>(top), order.end(),
                      [&](std::size_t a, std::size_t b) {
                        return coarse_score[a] > coarse_score[b] || (coarse_score[a] == coarse_score[b] && a < b);
                      });
    order.resize(top);
    // ... then refine the best on the map's segments and re-vote them (eq. 12).
    const DirectedSamples fine = sampleSegments(partial.segments, options_.fine_step);
    const double length = std::max(partial.totalLength(), 1e-9);
    cands.resize(top);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, top, 1),
                      [&](const tbb::blocked_range<std::size_t>& r) {
      EvaluationScratch scratch;
      for (std::size_t i = r.begin(); i < r.end(); ++i) {
        const auto& [k, p0] = starts[order[i]];
        // Wide gates pull a pose a few decimetres off into the basin; tight ones may then settle it
        // on the walls it really matches rather than between a wall and a near parallel one, or lose
        // pairs that held it: the field decides. A start already on its walls is refined with the
        // tight gates alone too: the wide ones also match a near parallel wall up to 0.3 m away
        // (the merged map keeps a second, slightly skewed copy of some long walls), whose pull can drag
        // the pose out of the tight gates' reach.
        const RefineResult wide = refineTransform(map_->index, partial.segments, p0, options_.refine, scratch);
        const Pose2 p1 = wide.ok ? wide.T_1_2 : p0;
        const RefineResult tight = refineTransform(map_->index, partial.segments, p1, options_.refine_tight, scratch);
        const RefineResult direct = refineTransform(map_->index, partial.segments, p0, options_.refine_tight, scratch);
        LocalizationCandidate& c = cands[i];
        c.pose = p1;
        c.likelihood = map_->field.score(fine, p1) * options_.fine_step / length;
        for (const RefineResult* t : {&tight, &direct}) {
          if (!t->ok) continue;
          const double l = map_->field.score(fine, t->T_1_2) * options_.fine_step / length;
          if (l > c.likelihood) c.pose = t->T_1_2, c.likelihood = l;
        }
        c.height = maxima[k].height;
        c.coarse = coarse_score[order[i]];
        c.segment_vote = segmentVote(map_->index, partial.segments, c.pose, options_, scratch, &c.pairs);
        c.conflict = map_->field.rayConflict(partial.free_space, c.pose, options_.conflict_margin,
                                             options_.conflict_ray_stride);
        c.score = options_.decide == LocalizerDecision::SegmentVote
                      ? c.segment_vote
                      : c.likelihood - options_.conflict_weight * c.conflict;
      }
    });
  });
  std::sort(cands.begin(), cands.end(), betterCandidate);
  result.candidates = cands.size();
  if (!cands.empty()) {
    result.found = true;
    result.pose = cands.front().pose;
    result.score = cands.front().score;
    for (std::size_t i = 1; i < cands.size(); ++i) {
      const PoseError e = poseError(cands.front().pose, cands[i].pose);
      if (e.trans > options_.distinct_translation || e.rot > options_.distinct_rotation) {
        result.runner_up = cands[i].pose;
        result.runner_up_score = cands[i].score;
        break;
      }
    }
    result.confidence = result.score > 0 ? std::clamp(1.0 - result.runner_up_score / result.score, 0.0, 1.0) : 0.0;
  }
  if (all) *all = std::move(cands);
  return result;
}

}  // namespace selfloc
