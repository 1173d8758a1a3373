#include "engine/grid/vote_grid.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "engine/error.h"
#include "engine/grid/cell_limit.h"

namespace selfloc {

namespace {

// Cell coordinates beyond this are refused before they are converted to integers (a cast of a larger
// double to long would be undefined); the kMaxCells limit refuses much smaller grids anyway.
constexpr double kMaxCellCoordinate = 1e15;

bool finite(const Vec2& p) { return std::isfinite(p.x()) && std::isfinite(p.y()); }

}  // namespace

void VoteGridOptions::validate() const {
  auto fail = [](const std::string& what) { throw InvalidArgument("vote grid: " + what); };
  if (!std::isfinite(resolution) || resolution <= 0.0)
    fail("resolution must be a positive number of metres, got " + std::to_string(resolution));
  if (!std::isfinite(hit_margin) || hit_margin < 0.0)
    fail("hit_margin must be >= 0 metres, got " + std::to_string(hit_margin));
  if (!std::isfinite(max_hit_margin) || max_hit_margin < hit_margin)
    fail("max_hit_margin must be >= hit_margin (" + std::to_string(hit_margin) + " m), got " +
         std::to_string(max_hit_margin));
  if (!std::isfinite(max_surface_gap) || max_surface_gap < 0.0)
    fail("max_surface_gap must be >= 0 metres, got " + std::to_string(max_surface_gap));
  if (free_vote <= 0) fail("free_vote must be positive, got " + std::to_string(free_vote));
  if (occupied_vote <= 0) fail("occupied_vote must be positive, got " + std::to_string(occupied_vote));
  if (min_vote < -32767 || max_vote > 32767)
    fail("min_vote and max_vote must lie in [-32767, 32767], got " + std::to_string(min_vote) + " and " +
         std::to_string(max_vote));
  if (min_vote > 0 || max_vote < 0)
    fail("min_vote <= 0 <= max_vote is required (a new cell starts at 0), got " + std::to_string(min_vote) +
         " and " + std::to_string(max_vote));
  if (occupied_threshold >= free_threshold)
    fail("occupied_threshold (" + std::to_string(occupied_threshold) + ") must be below free_threshold (" +
         std::to_string(free_threshold) + ")");
  if (occupied_threshold < min_vote)
    fail("occupied_threshold (" + std::to_string(occupied_threshold) + ") below min_vote (" +
         std::to_string(min_vote) + "): no cell could become an obstacle");
  if (free_threshold > max_vote)
    fail("free_threshold (" + std::to_string(free_threshold) + ") above max_vote (" + std::to_string(max_vote) +
         "): no cell could become free");
}

VoteGrid::VoteGrid(const VoteGridOptions& options) : options_(options) { options_.validate(); }

CellIndex VoteGrid::worldToCell(const Vec2& p) const {
  const double u = std::floor(p.x() / options_.resolution), v = std::floor(p.y() / options_.resolution);
  if (!(std::abs(u) < kMaxCellCoordinate && std::abs(v) < kMaxCellCoordinate))
    throw InvalidArgument("vote grid: point (" + std::to_string(p.x()) + ", " + std::to_string(p.y()) +
                          ") is not finite or too far from the origin");
  return {static_cast<long>(u), static_cast<long>(v)};
}

Vec2 VoteGrid::cellCorner(const CellIndex& c) const {
  return {static_cast<double>(c.x) * options_.resolution, static_cast<double>(c.y) * options_.resolution};
}

Vec2 VoteGrid::cellCenter(const CellIndex& c) const {
  return {(static_cast<double>(c.x) + 0.5) * options_.resolution,
          (static_cast<double>(c.y) + 0.5) * options_.resolution};
}

bool VoteGrid::inStorage(long cx, long cy) const {
  return cx >= store_min_.x && cy >= store_min_.y && cx - store_min_.x < store_w_ && cy - store_min_.y < store_h_;
}

std::size_t VoteGrid::storageIndex(long cx, long cy) const {
  return static_cast<std::size_t>(cy - store_min_.y) * static_cast<std::size_t>(store_w_) +
         static_cast<std::size_t>(cx - store_min_.x);
}

int VoteGrid::vote(long cx, long cy) const {
  if (!inStorage(cx, cy)) return 0;
  const std::int16_t v = cells_[storageIndex(cx, cy)].vote;
  return v == kUnobserved ? 0 : v;
}

bool VoteGrid::observed(long cx, long cy) const {
  return inStorage(cx, cy) && cells_[storageIndex(cx, cy)].vote != kUnobserved;
}

CellState VoteGrid::state(long cx, long cy) const {
  if (!observed(cx, cy)) return CellState::Unknown;
  const Cell& c = cells_[storageIndex(cx, cy)];
  const int v = c.vote;
  if (v >= options_.free_threshold) return CellState::Free;
  if (v <= options_.occupied_threshold) return CellState::Obstacle;
  if (!options_.neighbour_support || v > -options_.occupied_vote) return CellState::Unknown;
  // One net sighting: an obstacle when a neighbour holds obstacle evidence from another observation.
  for (long dy = -1; dy <= 1; ++dy)
    for (long dx = -1; dx <= 1; ++dx) {
      if ((dx == 0 && dy == 0) || !inStorage(cx + dx, cy + dy)) continue;
      const Cell& n = cells_[storageIndex(cx + dx, cy + dy)];
      if (n.vote == kUnobserved || n.vote > -options_.occupied_vote) continue;
      if (n.vote <= options_.occupied_threshold || n.hit != c.hit) return CellState::Obstacle;
    }
  return CellState::Unknown;
}

std::size_t VoteGrid::count(CellState s) const {
  std::size_t n = 0;
  for (long cy = min_.y; !empty_ && cy <= max_.y; ++cy)
    for (long cx = min_.x; cx <= max_.x; ++cx) n += state(cx, cy) == s;
  return n;
}

void VoteGrid::reserve(const CellIndex& lo, const CellIndex& hi) {
  if (store_w_ > 0 && inStorage(lo.x, lo.y) && inStorage(hi.x, hi.y)) return;
  CellIndex nlo = lo, nhi = hi;
  if (store_w_ > 0) {
    nlo = {std::min(lo.x, store_min_.x), std::min(lo.y, store_min_.y)};
    nhi = {std::max(hi.x, store_min_.x + store_w_ - 1), std::max(hi.y, store_min_.y + store_h_ - 1)};
  }
  auto cells = [](const CellIndex& a, const CellIndex& b) {
    return (static_cast<double>(b.x - a.x) + 1.0) * (static_cast<double>(b.y - a.y) + 1.0);
  };
  if (cells(nlo, nhi) > static_cast<double>(kMaxCells))
    throw InvalidArgument("vote grid: growing to cover cells (" + std::to_string(nlo.x) + ", " +
                          std::to_string(nlo.y) + ") .. (" + std::to_string(nhi.x) + ", " + std::to_string(nhi.y) +
                          ") would exceed " + std::to_string(kMaxCells) + " cells");
  // Grow with a margin on the sides that grew (half the current size, at least 32 cells), so a robot
  // driving off the edge reallocates O(log) times; drop the margin if it alone would break the limit.
  const long mx = std::max(32L, (nhi.x - nlo.x + 1) / 2), my = std::max(32L, (nhi.y - nlo.y + 1) / 2);
  const bool had = store_w_ > 0;
  CellIndex mlo{nlo.x - ((!had || lo.x < store_min_.x) ? mx : 0), nlo.y - ((!had || lo.y < store_min_.y) ? my : 0)};
  CellIndex mhi{nhi.x + ((!had || hi.x >= store_min_.x + store_w_) ? mx : 0),
                nhi.y + ((!had || hi.y >= store_min_.y + store_h_) ? my : 0)};
  checkCells(static_cast<double>(nhi.x - nlo.x) + 1.0, static_cast<double>(nhi.y - nlo.y) + 1.0,
             "vote grid: growing to cover cells (" + std::to_string(nlo.x) + ", " + std::to_string(nlo.y) + ") .. (" +
                 std::to_string(nhi.x) + ", " + std::to_string(nhi.y) + ")");
  if (cells(mlo, mhi) > static_cast<double>(std::min(kMaxCells, maxCells()))) {
    mlo = nlo;
    mhi = nhi;
  }
  const long w = mhi.x - mlo.x + 1, h = mhi.y - mlo.y + 1;
  std::vector<Cell> grown(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  for (long r = 0; r < store_h_; ++r) {
    const auto src = cells_.begin() + static_cast<std::ptrdiff_t>(r * store_w_);
    const std::size_t dst = static_cast<std::size_t>(store_min_.y + r - mlo.y) * static_cast<std::size_t>(w) +
                            static_cast<std::size_t>(store_min_.x - mlo.x);
    std::copy(src, src + store_w_, grown.begin() + static_cast<std::ptrdiff_t>(dst));
  }
  cells_ = std::move(grown);
  store_min_ = mlo;
  store_w_ = w;
  store_h_ = h;
}

void VoteGrid::applyVote(std::size_t index, long cx, long cy, int delta, std::uint16_t hit) {
  Cell& c = cells_[index];
  const int v = c.vote == kUnobserved ? 0 : c.vote;
  c.vote = static_cast<std::int16_t>(std::clamp(v + delta, options_.min_vote, options_.max_vote));
  if (hit) c.hit = hit;
  if (empty_) {
    min_ = max_ = {cx, cy};
    empty_ = false;
  } else {
    min_ = {std::min(min_.x, cx), std::min(min_.y, cy)};
    max_ = {std::max(max_.x, cx), std::max(max_.y, cy)};
  }
}

std::uint16_t VoteGrid::nextStamp() {
  observations_ = observations_ % 65535u + 1u;
  return static_cast<std::uint16_t>(observations_);
}

// Amanatides & Woo, "A fast voxel traversal algorithm for ray tracing" (1987), in 2-D, on a segment.
// The number of steps is fixed up front (|dx| + |dy| in cells, from the start cell to the end cell), and
// an axis that has reached the end cell's column or row never steps again, so the walk ends exactly in
// the end cell whatever the rounding of the crossing parameters.
template <class F>
void VoteGrid::traverse(const Vec2& a, const Vec2& b, F&& f) const {
  const CellIndex c0 = worldToCell(a), c1 = worldToCell(b);
  const double res = options_.resolution;
  const double ax = a.x() / res, ay = a.y() / res;
  const double dx = b.x() / res - ax, dy = b.y() / res - ay;
  const long sx = c1.x > c0.x ? 1 : -1, sy = c1.y > c0.y ? 1 : -1;
  long nx = std::abs(c1.x - c0.x), ny = std::abs(c1.y - c0.y);
  constexpr double inf = std::numeric_limits<double>::infinity();
  // Ray parameter t in [0, 1] at the next vertical (x) and horizontal (y) cell boundary, and per cell.
  double tmx = inf, tmy = inf, tdx = inf, tdy = inf;
  if (nx > 0) {
    tdx = 1.0 / std::abs(dx);
    tmx = ((sx > 0 ? static_cast<double>(c0.x) + 1.0 : static_cast<double>(c0.x)) - ax) / dx;
  }
  if (ny > 0) {
    tdy = 1.0 / std::abs(dy);
    tmy = ((sy > 0 ? static_cast<double>(c0.y) + 1.0 : static_cast<double>(c0.y)) - ay) / dy;
  }
  long cx = c0.x, cy = c0.y;
  while (nx + ny > 0) {
    f(cx, cy, false);
    if (ny == 0 || (nx > 0 && tmx <= tmy)) {
      cx += sx;
      tmx += tdx;
      --nx;
    } else {
      cy += sy;
      tmy += tdy;
      --ny;
    }
  }
  f(cx, cy, true);
}

void VoteGrid::addRay(const Vec2& origin, const Vec2& end, bool hit) {
  if (!finite(origin) || !finite(end)) throw InvalidArgument("vote grid: ray with a non-finite end point");
  const CellIndex c0 = worldToCell(origin), c1 = worldToCell(end);
  reserve({std::min(c0.x, c1.x), std::min(c0.y, c1.y)}, {std::max(c0.x, c1.x), std::max(c0.y, c1.y)});
  const std::uint16_t stamp = nextStamp();
  // A hit spares the cells within hit_margin before it (see VoteGridOptions::hit_margin).
  const bool spare = hit && options_.hit_margin > 0;
  const double stop = (end - origin).norm() - options_.hit_margin;
  const Vec2 dir = (end - origin).normalized();
  traverse(origin, end, [&](long cx, long cy, bool last) {
    if (!last) {
      if (!spare || (cellCenter({cx, cy}) - origin).dot(dir) < stop)
        applyVote(storageIndex(cx, cy), cx, cy, options_.free_vote, 0);
    }
    else if (hit)
      applyVote(storageIndex(cx, cy), cx, cy, -options_.occupied_vote, stamp);
  });
}

void VoteGrid::addScan(const Pose2& sensor, double angle_min, double angle_increment,
                       const std::vector<float>& ranges, double free_range_for_invalid) {
  if (!std::isfinite(sensor.x) || !std::isfinite(sensor.y) || !std::isfinite(sensor.theta))
    throw InvalidArgument("vote grid: scan with a non-finite sensor pose");
  if (!std::isfinite(angle_min) || !std::isfinite(angle_increment))
    throw InvalidArgument("vote grid: scan with a non-finite angle_min or angle_increment");
  if (!std::isfinite(free_range_for_invalid) || free_range_for_invalid < 0.0)
    throw InvalidArgument("vote grid: free_range_for_invalid must be >= 0, got " +
                          std::to_string(free_range_for_invalid));
  // Every bearing's end point (invalid rays too, so that neighbours keep their index).
  const Vec2 o = sensor.translation();
  const std::size_t n = ranges.size();
  std::vector<Vec2> ends(n), dirs(n);
  std::vector<std::uint8_t> kind(n, 0);  // 0: nothing, 1: free to its end, 2: hit
  bool any = false;
  for (std::size_t k = 0; k < n; ++k) {
    const double r = ranges[k];
    const bool valid = std::isfinite(r) && r > 0.0;
    if (!valid && free_range_for_invalid == 0.0) continue;
    const double a = sensor.theta + angle_min + static_cast<double>(k) * angle_increment;
    dirs[k] = Vec2(std::cos(a), std::sin(a));
    ends[k] = o + (valid ? r : free_range_for_invalid) * dirs[k];
    kind[k] = valid ? 2 : 1;
    any = true;
  }
  if (!any) return;

  // Grow once for the whole scan.
  CellIndex lo = worldToCell(o), hi = lo;
  for (std::size_t k = 0; k < n; ++k) {
    if (kind[k] == 0) continue;
    const CellIndex c = worldToCell(ends[k]);
    lo = {std::min(lo.x, c.x), std::min(lo.y, c.y)};
    hi = {std::max(hi.x, c.x), std::max(hi.y, c.y)};
  }
  reserve(lo, hi);
  const std::uint16_t stamp = nextStamp();

  // Surface links: returns k and k + 1 lie on one surface when both are hits at most max_surface_gap
  // apart and the surface goes straight on at one end: the step from k to k - 1, or from k + 1 to
  // k + 2, is within kMaxTurn of the line from k to k + 1. At a depth jump (an object's edge in front
  // of a wall, two rays on one bearing) the link runs along the rays and the steps on either side
  // across them, so it is not linked.
  std::vector<std::uint8_t> link(n, 0);  // link[k]: k and k + 1 are linked
  if (options_.max_surface_gap > 0.0) {
    constexpr double kMaxTurn = 0.25;  // tan of the largest turn: 14 degrees
    auto straightOn = [&](const Vec2& u, std::size_t from, long m) {
      if (m < 0 || m >= static_cast<long>(n) || kind[static_cast<std::size_t>(m)] != 2) return false;
      const Vec2 r = ends[static_cast<std::size_t>(m)] - ends[from];
      return std::abs(u.x() * r.y() - u.y() * r.x()) <= kMaxTurn * std::abs(u.dot(r));
    };
    for (std::size_t k = 0; k + 1 < n; ++k) {
      if (kind[k] != 2 || kind[k + 1] != 2) continue;
      const Vec2 d = ends[k + 1] - ends[k];
      const double gap = d.norm();
      if (gap <= 0.0 || gap > options_.max_surface_gap) continue;
      const Vec2 u = d / gap;
      link[k] = straightOn(u, k, static_cast<long>(k) - 1) || straightOn(u, k + 1, static_cast<long>(k) + 2);
    }
  }

  // Unit normal of the surface ray k hit, towards the sensor: from its linked neighbours (on each side
  // the next linked return, or the one after it when that is closer than two cells, a baseline whose
  // direction range noise would decide), the side less grazing to the ray; -dir (normal incidence)
  // for a return linked to none.
  const double min_baseline = 2.0 * options_.resolution;
  auto surfaceNormal = [&](std::size_t k) {
    const Vec2& dir = dirs[k];
    double best = -1.0;
    Vec2 tangent = Vec2::Zero();
    for (int side : {-1, 1}) {
      long j = static_cast<long>(k);
      for (int step = 0; step < 2; ++step) {
        const long next = j + side;
        const bool linked = side > 0 ? next < static_cast<long>(n) && link[static_cast<std::size_t>(j)]
                                     : next >= 0 && link[static_cast<std::size_t>(next)];
        if (!linked) break;
        j = next;
        if ((ends[static_cast<std::size_t>(j)] - ends[k]).norm() >= min_baseline) break;
      }
      if (j == static_cast<long>(k)) continue;
      const Vec2 t = (ends[static_cast<std::size_t>(j)] - ends[k]).normalized();
      const double sine = std::abs(dir.x() * t.y() - dir.y() * t.x());
      if (sine > best) best = sine, tangent = t;
    }
    if (best <= 0.0) return Vec2(-dir);
    const Vec2 normal(-tangent.y(), tangent.x());
    return normal.dot(dir) > 0.0 ? Vec2(-normal) : normal;
  };

  // Each sighting as (storage index << 1) | (free ? 1 : 0): after sorting, the first entry of an index
  // is a hit when any ray of the scan ended in that cell (or a linked surface crosses it).
  std::vector<std::uint64_t> seen;
  const double margin = options_.hit_margin, max_margin = std::max(options_.max_hit_margin, margin);
  for (std::size_t k = 0; k < n; ++k) {
    if (kind[k] == 0) continue;
    const bool hit = kind[k] == 2;
    const Vec2& end = ends[k];
    const Vec2& dir = dirs[k];
    // A hit spares the cells whose centres lie hit_margin or less in front of the surface it hit,
    // among those within max_hit_margin of its end along the ray.
    const bool spare = hit && margin > 0.0;
    const double spare_from = (end - o).dot(dir) - max_margin;
    const Vec2 normal = spare && max_margin > margin ? surfaceNormal(k) : Vec2(-dir);
    traverse(o, end, [&](long cx, long cy, bool last) {
      if (last && !hit) return;
      if (!last && spare) {
        const Vec2 c = cellCenter({cx, cy});
        if ((c - o).dot(dir) >= spare_from && (c - end).dot(normal) <= margin) return;
      }
      seen.push_back((static_cast<std::uint64_t>(storageIndex(cx, cy)) << 1) | (last ? 0u : 1u));
    });
    if (k + 1 < n && link[k])
      traverse(end, ends[k + 1], [&](long cx, long cy, bool) {
        seen.push_back(static_cast<std::uint64_t>(storageIndex(cx, cy)) << 1);
      });
  }
  std::sort(seen.begin(), seen.end());
  const auto w = static_cast<std::uint64_t>(store_w_);
  for (std::size_t i = 0; i < seen.size(); ++i) {
    if (i > 0 && (seen[i] >> 1) == (seen[i - 1] >> 1)) continue;
    const std::uint64_t index = seen[i] >> 1;
    const long cx = store_min_.x + static_cast<long>(index % w), cy = store_min_.y + static_cast<long>(index / w);
    if (seen[i] & 1u)
      applyVote(static_cast<std::size_t>(index), cx, cy, options_.free_vote, 0);
    else
      applyVote(static_cast<std::size_t>(index), cx, cy, -options_.occupied_vote, stamp);
  }
}

double freeCellIoU(const VoteGrid& a, const VoteGrid& b) {
  if (a.resolution() != b.resolution()) throw InvalidArgument("freeCellIoU: grids of different resolutions");
  if (a.empty() && b.empty()) return 0.0;
  const CellIndex a0 = a.firstCell(), b0 = b.firstCell();
  const long x0 = a.empty() ? b0.x : b.empty() ? a0.x : std::min(a0.x, b0.x);
  const long y0 = a.empty() ? b0.y : b.empty() ? a0.y : std::min(a0.y, b0.y);
  const long x1 = std::max(a.empty() ? x0 : a0.x + a.width() - 1, b.empty() ? x0 : b0.x + b.width() - 1);
  const long y1 = std::max(a.empty() ? y0 : a0.y + a.height() - 1, b.empty() ? y0 : b0.y + b.height() - 1);
  std::size_t both = 0, either = 0;
  for (long y = y0; y <= y1; ++y)
    for (long x = x0; x <= x1; ++x) {
      const bool fa = a.state(x, y) == CellState::Free, fb = b.state(x, y) == CellState::Free;
      both += fa && fb;
      either += fa || fb;
    }
  return either ? static_cast<double>(both) / static_cast<double>(either) : 0.0;
}

}  // namespace selfloc
