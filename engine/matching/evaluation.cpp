#include "engine/matching/evaluation.h"

#include <algorithm>
#include <cmath>

#include "engine/error.h"
#include "engine/grid/cell_limit.h"

namespace selfloc {

void MatchTestOptions::validate() const {
  if (!(max_angle > 0 && max_angle < std::numbers::pi / 2))
    throw InvalidArgument("match max_angle must be in (0, pi/2)");
  if (!(max_distance > 0)) throw InvalidArgument("match max_distance must be > 0");
  if (!(min_overlap >= 0)) throw InvalidArgument("match min_overlap must be >= 0");
}

bool SegmentTest::operator()(const Segment& s1, const Segment& s2, SegmentMatch& out) const {
  const Vec2 u1 = s1.b - s1.a;
  const Vec2 v2 = s2.b - s2.a;
  // Directed: a wall seen from its other side is another surface (see Segment). Tested first, as
  // it needs no square root and rejects about half of the pairs.
  if (u1.dot(v2) <= 0) return false;
  const double len1 = u1.norm();
  const double len2 = v2.norm();
  if (len1 <= 0 || len2 <= 0) return false;
  // Angle test on |sin| of the angle between the lines: cheaper than atan2 and monotone on [0, pi/2].
  const double cross = u1.x() * v2.y() - u1.y() * v2.x();
  if (std::abs(cross) > sin_max_angle * len1 * len2) return false;
  const Vec2 u = u1 / len1;
  const Vec2 n(-u.y(), u.x());
  const Vec2 pa = s2.a - s1.a, pb = s2.b - s1.a;
  double ta = pa.dot(u), tb = pb.dot(u);
  double da = pa.dot(n), db = pb.dot(n);
  if (ta > tb) std::swap(ta, tb), std::swap(da, db);
  const double lo = std::max(0.0, ta), hi = std::min(len1, tb);
  const double overlap = hi - lo;
  if (overlap < options.min_overlap || overlap <= 0) return false;
  const double span = tb - ta;
  const double slope = span > 1e-12 ? (db - da) / span : 0.0;
  const double d_lo = da + slope * (lo - ta), d_hi = da + slope * (hi - ta);
  if (std::abs(d_lo) > options.max_distance || std::abs(d_hi) > options.max_distance) return false;
  out = {overlap, lo, hi, d_lo, d_hi};
  return true;
}

SegmentIndex::SegmentIndex(const std::vector<Segment>& m1, double max_distance, double cell_size,
                           std::size_t grid_above)
    : m1_(&m1), linear_(m1.size() <= grid_above), cell_(cell_size), inv_cell_(1.0 / cell_size) {
  if (!(cell_size > 0)) throw InvalidArgument("SegmentIndex cell_size must be > 0");
  if (linear_) return;
  double xmin = 0, ymin = 0, xmax = 0, ymax = 0;
  bool first = true;
  for (const auto& s : m1) {
    for (const Vec2& p : {s.a, s.b}) {
      if (first) xmin = xmax = p.x(), ymin = ymax = p.y(), first = false;
      xmin = std::min(xmin, p.x()), xmax = std::max(xmax, p.x());
      ymin = std::min(ymin, p.y()), ymax = std::max(ymax, p.y());
    }
  }
  x0_ = xmin - max_distance - cell_;
  y0_ = ymin - max_distance - cell_;
  const char* what = "segment index: the segments' extent";
  checkCells(std::floor((xmax + max_distance + cell_ - x0_) / cell_) + 1,
             std::floor((ymax + max_distance + cell_ - y0_) / cell_) + 1, what);
  nx_ = static_cast<long>((xmax + max_distance + cell_ - x0_) / cell_) + 1;
  ny_ = static_cast<long>((ymax + max_distance + cell_ - y0_) / cell_) + 1;

  // A query visits the cells of sample points spaced half a cell along it, so any point of the query
  // within max_distance of a segment has a sample within a quarter cell, whose cell centre is within
  // half a diagonal more. A segment is therefore listed in every cell whose centre lies within
  // max_distance + (0.25 + 0.71) cells of it: a cell of margin covers both.
  std::vector<std::pair<long, std::uint32_t>> pairs;
  const double reach = max_distance + cell_;
  // The cells the loop below visits (each segment's dilated bounding box), bounded like the grid:
  // a few long diagonal segments could otherwise cost a time quadratic in the extent.
  double visits = 0;
  for (const Segment& s : m1)
    visits += (std::floor((std::abs(s.b.x() - s.a.x()) + 2 * reach) / cell_) + 2) *
              (std::floor((std::abs(s.b.y() - s.a.y()) + 2 * reach) / cell_) + 2);
  checkCells(visits, 1, "segment index: the cells its segments' bounding boxes cover");
  for (std::uint32_t i = 0; i < m1.size(); ++i) {
    const Segment& s = m1[i];
    const long cx0 = static_cast<long>((std::min(s.a.x(), s.b.x()) - reach - x0_) / cell_);
    const long cx1 = static_cast<long>((std::max(s.a.x(), s.b.x()) + reach - x0_) / cell_);
    const long cy0 = static_cast<long>((std::min(s.a.y(), s.b.y()) - reach - y0_) / cell_);
    const long cy1 = static_cast<long>((std::max(s.a.y(), s.b.y()) + reach - y0_) / cell_);
    const Vec2 d = s.b - s.a;
    const double dd = std::max(d.squaredNorm(), 1e-18);
    for (long cy = std::max(0L, cy0); cy <= std::min(ny_ - 1, cy1); ++cy)
      for (long cx = std::max(0L, cx0); cx <= std::min(nx_ - 1, cx1); ++cx) {
        const Vec2 c(x0_ + (cx + 0.5) * cell_, y0_ + (cy + 0.5) * cell_);
        const double t = std::clamp((c - s.a).dot(d) / dd, 0.0, 1.0);
        if ((s.a + t * d - c).norm() <= reach) pairs.emplace_back(cy * nx_ + cx, i);
      }
  }
  std::sort(pairs.begin(), pairs.end());
  start_.assign(static_cast<std::size_t>(nx_ * ny_ + 1), 0);
  items_.resize(pairs.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    ++start_[pairs[k].first + 1];
    items_[k] = pairs[k].second;
  }
  for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
}

long SegmentIndex::cellOf(double x, double y) const {
  // A product rather than a quotient (the hot loop of every measure): it can differ from the
  // quotient in the last bit, which moves a point across a cell border only within a hair of it,
  // and the cells are dilated by a margin (0.04 cell) wider than that.
  const double fx = (x - x0_) * inv_cell_, fy = (y - y0_) * inv_cell_;
  if (!(fx >= 0 && fy >= 0 && fx < nx_ && fy < ny_)) return -1;  // also rejects NaN
  return static_cast<long>(fy) * nx_ + static_cast<long>(fx);
}

void EvaluationScratch::reset(std::size_t n1) {
  matched.assign(n1, 0.0);
  if (stamp.size() != n1) stamp.assign(n1, 0), epoch = 0;
}

double measureTransform(const SegmentIndex& index, const std::vector<Segment>& m2, const Pose2& T,
                        const MatchTestOptions& options, EvaluationScratch& scratch) {
  const auto& m1 = index.segments();
  scratch.reset(m1.size());
  const SegmentTest test(options);
  SegmentMatch m;
  const PoseApplier apply(T);  // s.transformed(T), the same bits
  for (const Segment& s : m2) {
    const Segment q{apply(s.a), apply(s.b)};
    index.forEachNear(q, scratch.stamp, scratch.epoch, [&](std::uint32_t i) {
      if (test(m1[i], q, m)) scratch.matched[i] += m.overlap;
    });
  }
  double total = 0;
  for (std::size_t i = 0; i < m1.size(); ++i) total += std::min(scratch.matched[i], m1[i].length());
  return total;
}

double measureTransformBruteForce(const std::vector<Segment>& m1, const std::vector<Segment>& m2,
                                  const Pose2& T, const MatchTestOptions& options) {
  std::vector<double> matched(m1.size(), 0.0);
  const SegmentTest test(options);
  SegmentMatch m;
  for (const Segment& s : m2) {
    const Segment q = s.transformed(T);
    for (std::size_t i = 0; i < m1.size(); ++i)
      if (test(m1[i], q, m)) matched[i] += m.overlap;
  }
  double total = 0;
  for (std::size_t i = 0; i < m1.size(); ++i) total += std::min(matched[i], m1[i].length());
  return total;
}

}  // namespace selfloc
