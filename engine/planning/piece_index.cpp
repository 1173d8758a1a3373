#include "engine/planning/piece_index.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/error.h"

namespace selfloc::planning {

bool segmentEntersPiece(const ConvexPiece& piece, const Vec2& a, const Vec2& b, double tolerance) {
  // Clip the segment's parameter to where it lies deeper than `tolerance` behind every side.
  const Vec2 d = b - a;
  double t0 = 0.0, t1 = 1.0;
  for (std::size_t i = 0; i < piece.normal.size(); ++i) {
    const double f0 = piece.normal[i].dot(a) - piece.offset[i] - tolerance;
    const double f1 = piece.normal[i].dot(d);
    if (std::abs(f1) < 1e-300) {
      if (f0 <= 0) return false;
      continue;
    }
    const double t = -f0 / f1;
    if (f1 > 0)
      t0 = std::max(t0, t);
    else
      t1 = std::min(t1, t);
    if (t0 >= t1) return false;
  }
  return t0 < t1;
}

PieceIndex::PieceIndex(const std::vector<ConvexPiece>* pieces, double bucket_m, double tolerance)
    : pieces_(pieces), bucket_(bucket_m), tolerance_(tolerance) {
  indexFrom(0);
}

long PieceIndex::bx(double x) const {
  return std::clamp(static_cast<long>(std::floor((x - origin_.x()) / bucket_)), 0L, nx_ - 1);
}
long PieceIndex::by(double y) const {
  return std::clamp(static_cast<long>(std::floor((y - origin_.y()) / bucket_)), 0L, ny_ - 1);
}

void PieceIndex::cover(const Vec2& lo, const Vec2& hi) {
  // A grid of at most ~4M buckets: beyond that the buckets grow.
  const Vec2 size = (hi - lo).cwiseMax(Vec2::Constant(1e-3));
  while ((size.x() / bucket_ + 1) * (size.y() / bucket_ + 1) > 4.0e6) bucket_ *= 2;
  origin_ = lo;
  nx_ = static_cast<long>(std::floor(size.x() / bucket_)) + 1;
  ny_ = static_cast<long>(std::floor(size.y() / bucket_)) + 1;
  buckets_.assign(static_cast<std::size_t>(nx_ * ny_), {});
  indexed_ = 0;
}

void PieceIndex::insert(std::size_t k) {
  const ConvexPiece& p = (*pieces_)[k];
  for (long y = by(p.lo.y()); y <= by(p.hi.y()); ++y)
    for (long x = bx(p.lo.x()); x <= bx(p.hi.x()); ++x)
      buckets_[static_cast<std::size_t>(y * nx_ + x)].push_back(static_cast<std::uint32_t>(k));
}

void PieceIndex::indexFrom(std::size_t first) {
  const auto& ps = *pieces_;
  if (ps.size() > std::numeric_limits<std::uint32_t>::max()) throw InvalidArgument("PieceIndex: too many pieces");
  bool inside = nx_ > 0;
  Vec2 lo = inside ? origin_ : Vec2::Constant(std::numeric_limits<double>::infinity());
  Vec2 hi = inside ? Vec2(origin_ + bucket_ * Vec2(static_cast<double>(nx_), static_cast<double>(ny_)))
                   : Vec2::Constant(-std::numeric_limits<double>::infinity());
  for (std::size_t k = first; k < ps.size(); ++k) {
    if (ps[k].lo.x() < lo.x() || ps[k].lo.y() < lo.y() || ps[k].hi.x() > hi.x() || ps[k].hi.y() > hi.y())
      inside = false;
    lo = lo.cwiseMin(ps[k].lo);
    hi = hi.cwiseMax(ps[k].hi);
  }
  if (ps.empty()) {
    nx_ = ny_ = 0;
    buckets_.clear();
    indexed_ = 0;
    return;
  }
  if (!inside) {
    // Re-cover with a margin, so that a few more pieces nearby do not re-cover again.
    const Vec2 margin = Vec2::Constant(std::max(1.0, 0.1 * (hi - lo).maxCoeff()));
    cover(lo - margin, hi + margin);
  }
  for (std::size_t k = indexed_; k < ps.size(); ++k) insert(k);
  indexed_ = ps.size();
}

bool PieceIndex::segmentBlocked(const Vec2& a, const Vec2& b, Scratch& s) const {
  if (nx_ == 0) return false;
  const auto& ps = *pieces_;
  if (s.mark.size() < ps.size()) s.mark.resize(ps.size(), 0);
  if (++s.stamp == 0) {
    std::fill(s.mark.begin(), s.mark.end(), 0);
    s.stamp = 1;
  }
  // Clip to the grid's box (Liang-Barsky); outside it there are no pieces.
  const Vec2 d = b - a;
  const Vec2 lo = origin_, hi = origin_ + bucket_ * Vec2(static_cast<double>(nx_), static_cast<double>(ny_));
  double t0 = 0, t1 = 1;
  for (int ax = 0; ax < 2; ++ax) {
    if (std::abs(d[ax]) < 1e-300) {
      if (a[ax] < lo[ax] || a[ax] > hi[ax]) return false;
      continue;
    }
    double ta = (lo[ax] - a[ax]) / d[ax], tb = (hi[ax] - a[ax]) / d[ax];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  const auto testBucket = [&](long x, long y) {
    for (std::uint32_t k : buckets_[static_cast<std::size_t>(y * nx_ + x)]) {
      if (s.mark[k] == s.stamp) continue;
      s.mark[k] = s.stamp;
      const ConvexPiece& p = ps[k];
      if (std::max(a.x(), b.x()) < p.lo.x() || std::min(a.x(), b.x()) > p.hi.x() ||
          std::max(a.y(), b.y()) < p.lo.y() || std::min(a.y(), b.y()) > p.hi.y())
        continue;
      if (segmentEntersPiece(p, a, b, tolerance_)) return true;
    }
    return false;
  };
  // Walk the buckets from the clipped start to the clipped end.
  const Vec2 p0 = (a + t0 * d - origin_) / bucket_, p1 = (a + t1 * d - origin_) / bucket_;
  long x = std::clamp(static_cast<long>(std::floor(p0.x())), 0L, nx_ - 1);
  long y = std::clamp(static_cast<long>(std::floor(p0.y())), 0L, ny_ - 1);
  const long xe = std::clamp(static_cast<long>(std::floor(p1.x())), 0L, nx_ - 1);
  const long ye = std::clamp(static_cast<long>(std::floor(p1.y())), 0L, ny_ - 1);
  const Vec2 dd = p1 - p0;
  const long sx = dd.x() > 0 ? 1 : -1, sy = dd.y() > 0 ? 1 : -1;
  const double inf = std::numeric_limits<double>::infinity();
  const double tdx = std::abs(dd.x()) > 1e-300 ? 1.0 / std::abs(dd.x()) : inf;
  const double tdy = std::abs(dd.y()) > 1e-300 ? 1.0 / std::abs(dd.y()) : inf;
  double tmx = std::abs(dd.x()) > 1e-300 ? ((sx > 0 ? (static_cast<double>(x) + 1 - p0.x()) : (p0.x() - static_cast<double>(x))) * tdx) : inf;
  double tmy = std::abs(dd.y()) > 1e-300 ? ((sy > 0 ? (static_cast<double>(y) + 1 - p0.y()) : (p0.y() - static_cast<double>(y))) * tdy) : inf;
  const long max_steps = 2 * (nx_ + ny_) + 4;
  for (long step = 0; step < max_steps; ++step) {
    if (testBucket(x, y)) return true;
    if (x == xe && y == ye) break;
    // A segment through a bucket corner also visits the bucket beside the corner it passes (ties).
    if (tmx < tmy) {
      x += sx;
      tmx += tdx;
    } else if (tmy < tmx) {
      y += sy;
      tmy += tdy;
    } else {
      if (x + sx >= 0 && x + sx < nx_ && testBucket(x + sx, y)) return true;
      x += sx;
      y += sy;
      tmx += tdx;
      tmy += tdy;
    }
    if (x < 0 || y < 0 || x >= nx_ || y >= ny_) break;
  }
  return false;
}

double PieceIndex::depth(const Vec2& p, std::size_t except) const {
  double best = -std::numeric_limits<double>::infinity();
  if (nx_ == 0) return best;
  const Vec2 q = (p - origin_) / bucket_;
  if (q.x() < 0 || q.y() < 0 || q.x() >= static_cast<double>(nx_) || q.y() >= static_cast<double>(ny_)) return best;
  for (std::uint32_t k : buckets_[static_cast<std::size_t>(by(p.y()) * nx_ + bx(p.x()))]) {
    if (k == except) continue;
    const ConvexPiece& c = (*pieces_)[k];
    if (p.x() < c.lo.x() || p.x() > c.hi.x() || p.y() < c.lo.y() || p.y() > c.hi.y()) continue;
    best = std::max(best, c.depth(p));
  }
  return best;
}

}  // namespace selfloc::planning
