#include "engine/grid/vectorize.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>

#include "engine/error.h"

namespace selfloc {

namespace {

// The method: a split-and-merge along traced contours, every step (near) linear in the faces.
//   1. Faces are linked into chains: the successor of a face is the face that continues the same
//      obstacle surface at its end vertex. Where two obstacle cells touch only at a corner the surface
//      follows the obstacle around that corner (obstacles are 8-connected), so a staircase wall at
//      any angle is one chain. Chains end where the surface runs into unknown cells; around an
//      obstacle or a room they close. Chains too small to hold a segment are skipped here.
//   2. Each chain is split recursively at the face whose midpoint is farthest from the chord of the
//      midpoints, while that is more than max_line_distance (a closed chain first at the face
//      farthest from its start). Midpoints sample the wall surface: on a straight wall at any angle
//      they lie within half a cell of it, so a clean wall is never cut.
//   3. Neighbouring pieces are merged again (also across the start of a closed chain) while the
//      total-least-squares line of their face midpoints fits them as a wall fits its own: RMS distance
//      at most max_line_distance / 2 (a clean wall: 0.29 cell), no face farther than
//      2 * max_line_distance (a bump or notch a cell or two deep is absorbed), and, between two pieces
//      that would each be a segment on their own, directions within max_angle_difference plus what the
//      quantization of a short piece explains (atan(1 / length in cells) each).
//   4. The cut between two neighbouring pieces is moved by up to three faces to where the faces
//      around it fit their own piece's line best; each piece's line is fitted again to its face
//      midpoints and its ends are the projections of its first and last vertex. Two kept pieces that
//      meet at more than 30 degrees, with at most 3 * min_cells faces of dropped pieces between them,
//      end at the crossing of their lines when it is within 2 cells of the chain between them: the
//      corner of a rotated room is where its walls meet, not on the staircase.
//   5. Pieces shorter than min_length or with fewer than min_cells faces are dropped.

// ---- The raster ------------------------------------------------------------------------------------
// States in a byte raster with a one-cell Unknown border, so the neighbours of any grid cell (the
// diagonal ones too) are inside it without a bounds check. A face is coded as cell * 4 + side, with
// the cell's index in this raster and side 0 east, 1 north, 2 west, 3 south: the side of the obstacle
// cell whose neighbour is free. Its normal points to that neighbour; its direction is the normal
// turned by -90 degrees (free on the left), which is the side before it: (side + 3) % 4.

enum : std::uint8_t { kUnknown = 0, kFree = 1, kObstacle = 2 };

class Raster {
 public:
  Raster(const OccupancyGrid& g, const VectorizeOptions& o) : stride_(g.width + 2) {
    s_.assign(static_cast<std::size_t>(stride_) * static_cast<std::size_t>(g.height + 2), kUnknown);
    for (long y = 0; y < g.height; ++y)
      for (long x = 0; x < g.width; ++x) {
        const CellState c = g.cells[static_cast<std::size_t>(y * g.width + x)];
        s_[static_cast<std::size_t>(index(x, y))] =
            c == CellState::Free ? kFree : c == CellState::Obstacle ? kObstacle : kUnknown;
      }
    off_[0] = 1;
    off_[1] = stride_;
    off_[2] = -1;
    off_[3] = -stride_;
    if (!o.close_obstacle_gaps && !o.fill_unknown_gaps && !o.fill_seams) return;
    // Every rule is decided on the grid as given (the marks are neither free nor obstacle while
    // deciding), so nothing spreads; a cell that two rules claim takes the first.
    constexpr std::uint8_t kToFree = 3, kToObstacle = 4;
    std::vector<std::uint8_t> near;  // obstacle within one cell (8-neighbourhood): the 3x3 dilation
    if (o.close_obstacle_gaps) {
      near.assign(s_.size(), 0);
      for (long y = 0; y < g.height; ++y)
        for (long x = 0; x < g.width; ++x) {
          const long i = index(x, y);
          bool any = false;
          for (long dy = -1; dy <= 1 && !any; ++dy)
            for (long dx = -1; dx <= 1 && !any; ++dx) any = obstacle(i + dy * stride_ + dx);
          near[static_cast<std::size_t>(i)] = any;
        }
    }
    for (long y = 0; y < g.height; ++y)
      for (long x = 0; x < g.width; ++x) {
        const long i = index(x, y);
        if (s_[static_cast<std::size_t>(i)] != kUnknown) continue;
        if (o.close_obstacle_gaps) {  // the 3x3 closing: every cell of its 3x3 is near an obstacle
          bool all = true;
          for (long dy = -1; dy <= 1 && all; ++dy)
            for (long dx = -1; dx <= 1 && all; ++dx) all = near[static_cast<std::size_t>(i + dy * stride_ + dx)];
          if (all) {
            s_[static_cast<std::size_t>(i)] = kToObstacle;
            continue;
          }
        }
        if (o.fill_unknown_gaps && free(i + 1) + free(i - 1) + free(i + stride_) + free(i - stride_) >= 2) {
          s_[static_cast<std::size_t>(i)] = kToFree;
          continue;
        }
        bool seam = false;
        for (int side = 0; side < 2 && o.fill_seams && !seam; ++side) {
          const long d = offset(side);  // east-west, then north-south
          seam = (obstacle(i + d) && free(i - d)) || (obstacle(i - d) && free(i + d));
        }
        if (seam) s_[static_cast<std::size_t>(i)] = kToFree;
      }
    for (std::uint8_t& c : s_) {
      if (c == kToFree) c = kFree;
      if (c == kToObstacle) c = kObstacle;
    }
  }
  long index(long x, long y) const { return (y + 1) * stride_ + (x + 1); }
  long cellX(long i) const { return i % stride_ - 1; }
  long cellY(long i) const { return i / stride_ - 1; }
  bool obstacle(long i) const { return s_[static_cast<std::size_t>(i)] == kObstacle; }
  bool free(long i) const { return s_[static_cast<std::size_t>(i)] == kFree; }
  long offset(int side) const { return off_[side & 3]; }
  std::size_t size() const { return s_.size(); }

  // The face that continues the surface of face f at its end vertex, or -1 where it runs into unknown
  // cells. With c the obstacle cell, n the normal and d the direction: A = c + n + d is the cell
  // diagonally ahead on the free side, B = c + d the cell ahead. A obstacle: the surface turns towards
  // the free side onto A (also when B is free and only A's corner touches c: obstacles are
  // 8-connected). A free and B obstacle: it goes straight on along B. B free: it turns round c.
  std::int64_t successor(std::int64_t f) const {
    const long c = static_cast<long>(f >> 2);
    const int s = static_cast<int>(f & 3);
    const long n = offset(s), d = offset(s + 3);
    const long a = c + n + d, b = c + d;
    if (obstacle(a)) return code(a, s + 1);
    if (free(a) && obstacle(b)) return code(b, s);
    if (free(b)) return code(c, s + 3);
    return -1;
  }
  // The inverse of successor(): the face whose successor is f, or -1.
  std::int64_t predecessor(std::int64_t f) const {
    const long c = static_cast<long>(f >> 2);
    const int s = static_cast<int>(f & 3);
    const long n = offset(s), d = offset(s + 3);
    const long p = c + n - d, back = c - d;
    if (obstacle(p)) return code(p, s + 3);
    if (free(p) && obstacle(back)) return code(back, s);
    if (free(back)) return code(c, s + 1);
    return -1;
  }
  static std::int64_t code(long cell, int side) { return static_cast<std::int64_t>(cell) * 4 + (side & 3); }

 private:
  long stride_;
  long off_[4] = {};
  std::vector<std::uint8_t> s_;
};

// ---- One chain -----------------------------------------------------------------------------------
// Geometry in cell units relative to the grid's lower-left corner (a lattice vertex (x, y) is the
// world point origin + resolution * (x, y)). Pieces are face ranges [begin, end); on a closed chain
// indices run past the end and wrap.

struct Line {
  Vec2 point = Vec2::Zero();  // the centroid of the midpoints
  Vec2 dir = Vec2::UnitX();   // unit, oriented along the chain
  double distance(const Vec2& p) const {
    const Vec2 r = p - point;
    return std::abs(dir.x() * r.y() - dir.y() * r.x());
  }
  Vec2 project(const Vec2& p) const { return point + dir * dir.dot(p - point); }
};

struct Piece {
  long begin = 0, end = 0;
  long size() const { return end - begin; }
};

class Chain {
 public:
  Chain(const Raster& r, const std::vector<std::int64_t>& faces, bool closed, double resolution)
      : closed_(closed), m_(static_cast<long>(faces.size())), resolution_(resolution) {
    vertex_.reserve(faces.size() + 1);
    mid_.reserve(faces.size());
    for (const std::int64_t f : faces) {
      const long c = static_cast<long>(f >> 2);
      const double x = static_cast<double>(r.cellX(c)), y = static_cast<double>(r.cellY(c));
      // Start vertex and direction of each side (see Raster).
      Vec2 start, d;
      switch (f & 3) {
        case 0: start = {x + 1, y + 1}, d = {0, -1}; break;
        case 1: start = {x, y + 1}, d = {1, 0}; break;
        case 2: start = {x, y}, d = {0, 1}; break;
        default: start = {x + 1, y}, d = {-1, 0}; break;
      }
      vertex_.push_back(start);
      mid_.push_back(start + 0.5 * d);
    }
    vertex_.push_back(closed ? vertex_.front() : vertex_.back() + 2.0 * (mid_.back() - vertex_.back()));
    // Prefix sums of the midpoints relative to the first vertex (small numbers, little cancellation)
    // make the line of any range O(1).
    ref_ = vertex_.front();
    sums_.assign(faces.size() + 1, {});
    for (long i = 0; i < m_; ++i) {
      const Vec2 p = mid_[static_cast<std::size_t>(i)] - ref_;
      Sums s = sums_[static_cast<std::size_t>(i)];
      s.x += p.x(), s.y += p.y(), s.xx += p.x() * p.x(), s.xy += p.x() * p.y(), s.yy += p.y() * p.y();
      sums_[static_cast<std::size_t>(i + 1)] = s;
    }
  }

  long faces() const { return m_; }
  double resolution() const { return resolution_; }  // metres per cell
  bool closed() const { return closed_; }
  // Vertex i (the start of face i); on a closed chain i wraps.
  const Vec2& vertex(long i) const { return vertex_[static_cast<std::size_t>(closed_ ? i % m_ : i)]; }
  const Vec2& midpoint(long i) const { return mid_[static_cast<std::size_t>(i % m_)]; }

  // Total-least-squares line of the midpoints of faces [p.begin, p.end), oriented from the piece's
  // first vertex towards its last.
  Line fit(const Piece& p) const {
    const Sums s = sum(p);
    const double n = static_cast<double>(p.size());
    const double mx = s.x / n, my = s.y / n;
    const double cxx = s.xx / n - mx * mx, cxy = s.xy / n - mx * my, cyy = s.yy / n - my * my;
    const double angle = 0.5 * std::atan2(2.0 * cxy, cxx - cyy);
    Line l;
    l.point = ref_ + Vec2(mx, my);
    l.dir = {std::cos(angle), std::sin(angle)};
    if (l.dir.dot(vertex(p.end) - vertex(p.begin)) < 0.0) l.dir = -l.dir;
    return l;
  }
  // Mean squared distance of the midpoints from fit(p): the smaller eigenvalue of their covariance.
  double meanSquaredResidual(const Piece& p) const {
    const Sums s = sum(p);
    const double n = static_cast<double>(p.size());
    const double mx = s.x / n, my = s.y / n;
    const double cxx = s.xx / n - mx * mx, cxy = s.xy / n - mx * my, cyy = s.yy / n - my * my;
    const double half_gap = std::sqrt(0.25 * (cxx - cyy) * (cxx - cyy) + cxy * cxy);
    return std::max(0.0, 0.5 * (cxx + cyy) - half_gap);
  }
  double maxResidual(const Piece& p, const Line& l) const {
    double worst = 0.0;
    for (long i = p.begin; i < p.end; ++i) worst = std::max(worst, l.distance(midpoint(i)));
    return worst;
  }

 private:
  struct Sums {
    double x = 0, y = 0, xx = 0, xy = 0, yy = 0;
  };
  Sums sum(const Piece& p) const {
    auto at = [&](long i) { return sums_[static_cast<std::size_t>(i)]; };
    auto diff = [](const Sums& a, const Sums& b) {
      return Sums{a.x - b.x, a.y - b.y, a.xx - b.xx, a.xy - b.xy, a.yy - b.yy};
    };
    // On a closed chain a piece may be given one turn later (begin >= m) or wrap past the end.
    const long begin = p.begin >= m_ ? p.begin - m_ : p.begin, end = p.end - (p.begin - begin);
    if (end <= m_) return diff(at(end), at(begin));
    const Sums tail = diff(at(m_), at(begin)), head = at(end - m_);  // [begin, m) + [0, end - m)
    return Sums{tail.x + head.x, tail.y + head.y, tail.xx + head.xx, tail.xy + head.xy, tail.yy + head.yy};
  }

  bool closed_;
  long m_;
  double resolution_;
  Vec2 ref_ = Vec2::Zero();
  std::vector<Vec2> vertex_;  // m + 1 entries; the last is the end of the last face
  std::vector<Vec2> mid_;
  std::vector<Sums> sums_;
};

// Step 2: recursive split of faces [first, last) at the face whose midpoint is farthest from the chord
// between the first and last midpoints, while that is more than `tol`. The midpoints are where the
// wall surface is sampled: on a straight wall at any angle they lie within half a cell of it (the
// vertices of its staircase within 0.71 cell), so a clean wall is never cut.
void split(const Chain& ch, long first, long last, double tol, std::vector<Piece>& out) {
  std::vector<Piece> stack{{first, last}};
  while (!stack.empty()) {
    const Piece p = stack.back();
    stack.pop_back();
    long worst_at = -1;
    if (p.size() >= 3) {
      const Vec2 a = ch.midpoint(p.begin), b = ch.midpoint(p.end - 1);
      const Vec2 ab = b - a;
      const double len = ab.norm();
      double worst = tol;
      for (long i = p.begin + 1; i < p.end - 1; ++i) {
        const Vec2 r = ch.midpoint(i) - a;
        // A chain that comes back to its start (the two sides of a spike): distance to the start.
        const double dist = len > 1e-9 ? std::abs(ab.x() * r.y() - ab.y() * r.x()) / len : r.norm();
        if (dist > worst) worst = dist, worst_at = i;
      }
    }
    if (worst_at < 0) {
      out.push_back(p);
    } else {  // the second half goes on the stack first, so pieces come out in chain order
      stack.push_back({worst_at, p.end});
      stack.push_back({p.begin, worst_at});
    }
  }
}

// How far the direction of a piece can be off from quantization alone: its ends are known to about
// half a cell each, so atan(1 / length in cells).
double directionSlack(const Chain& ch, const Piece& p) {
  return std::atan2(1.0, (ch.vertex(p.end) - ch.vertex(p.begin)).norm());
}

// A piece that would be a segment on its own (before its ends are placed).
bool segmentWorthy(const Chain& ch, const Piece& p, const VectorizeOptions& o) {
  return p.size() >= o.min_cells && (ch.vertex(p.end) - ch.vertex(p.begin)).norm() * ch.resolution() >= o.min_length;
}

// Step 3's test. The joint line must fit the faces of both pieces as a wall fits its own: a clean wall
// at any angle has its midpoints within half a cell of its line (RMS 0.29 cell), so the RMS limit is
// half of max_line_distance; single faces may be up to twice it off, so that a bump or a notch a cell
// or two deep in a long wall (a chair leg, a missed cell) does not cut it.

bool mergeable(const Chain& ch, const Piece& a, const Piece& b, const VectorizeOptions& o) {
  const Piece u{a.begin, b.end};
  if (ch.meanSquaredResidual(u) > 0.25 * o.max_line_distance * o.max_line_distance) return false;
  // Directions are compared only between pieces that would be segments on their own: that is where
  // two walls meeting at a shallow angle must stay apart. A shorter piece (the side of a bump, a step
  // of a staircase) has no direction worth the name and is judged by the distances alone.
  if (segmentWorthy(ch, a, o) && segmentWorthy(ch, b, o)) {
    const Vec2 da = ch.fit(a).dir, db = ch.fit(b).dir;
    const double diff = directionDifference(std::atan2(da.y(), da.x()), std::atan2(db.y(), db.x()));
    if (diff > o.max_angle_difference + directionSlack(ch, a) + directionSlack(ch, b)) return false;
  }
  return ch.maxResidual(u, ch.fit(u)) <= 2.0 * o.max_line_distance;
}

// Step 3.
std::vector<Piece> merge(const Chain& ch, std::vector<Piece> pieces, const VectorizeOptions& o) {
  for (bool changed = true; changed;) {
    changed = false;
    std::vector<Piece> out;
    for (const Piece& p : pieces) {
      if (!out.empty() && mergeable(ch, out.back(), p, o)) {
        out.back().end = p.end;
        changed = true;
      } else {
        out.push_back(p);
      }
    }
    // Across the start of a closed chain: the last piece absorbs the first, wrapping past the end.
    if (ch.closed() && out.size() >= 2 && mergeable(ch, out.back(), {out.front().begin + ch.faces(), out.front().end + ch.faces()}, o)) {
      out.back().end = out.front().end + ch.faces();
      out.erase(out.begin());
      changed = true;
    }
    pieces = std::move(out);
  }
  return pieces;
}

// Step 4, the cut: moves the boundary between a and b (a.end == b.begin) to where the faces around it
// are closest to their own piece's line. Ties keep the cut where it is.
void moveCut(const Chain& ch, Piece& a, Piece& b) {
  const long reach = std::min<long>(3, std::min(a.size(), b.size()) - 1);
  if (reach <= 0) return;
  const Line la = ch.fit(a), lb = ch.fit(b);
  const long lo = a.end - reach, hi = a.end + reach;
  auto cost = [&](long cut) {
    double c = 0.0;
    for (long i = lo; i < hi; ++i) {
      const double d = i < cut ? la.distance(ch.midpoint(i)) : lb.distance(ch.midpoint(i));
      c += d * d;
    }
    return c;
  };
  long best = a.end;
  double best_cost = cost(best) - 1e-9;
  for (long cut = lo; cut <= hi; ++cut) {
    const double c = cost(cut);
    if (c < best_cost) best = cut, best_cost = c;
  }
  a.end = b.begin = best;
}

// The crossing of two lines, or nothing when they are closer to parallel than the corner angle.
bool crossing(const Line& a, const Line& b, Vec2& at) {
  constexpr double kMinCornerAngle = 30.0 * std::numbers::pi / 180.0;  // below, fit noise moves it far
  const double det = a.dir.x() * b.dir.y() - a.dir.y() * b.dir.x();
  if (std::abs(det) < std::sin(kMinCornerAngle)) return false;
  const Vec2 r = b.point - a.point;
  const double t = (r.x() * b.dir.y() - r.y() * b.dir.x()) / det;
  at = a.point + t * a.dir;
  return true;
}

void vectorizeChain(const Chain& ch, const VectorizeOptions& o, const OccupancyGrid& g, std::vector<Segment>& out) {
  const long m = ch.faces();
  std::vector<Piece> pieces;
  if (!ch.closed()) {
    split(ch, 0, m, o.max_line_distance, pieces);
  } else {
    long far = 0;
    for (long i = 1; i < m; ++i)
      if ((ch.midpoint(i) - ch.midpoint(0)).squaredNorm() > (ch.midpoint(far) - ch.midpoint(0)).squaredNorm()) far = i;
    if (far == 0) return;
    split(ch, 0, far, o.max_line_distance, pieces);
    split(ch, far, m, o.max_line_distance, pieces);
  }
  pieces = merge(ch, std::move(pieces), o);
  if (pieces.empty()) return;

  const std::size_t np = pieces.size();
  const bool ring = ch.closed() && np >= 2;
  // The pairs of neighbours: i and i + 1, and on a closed chain the last and the first (whose begin is
  // shifted by one turn so that the pair is contiguous in the wrapped index).
  const std::size_t pairs = ring ? np : np - 1;
  for (std::size_t i = 0; i < pairs; ++i) {
    Piece& a = pieces[i];
    Piece& b = pieces[(i + 1) % np];
    if (i + 1 < np) {
      moveCut(ch, a, b);
    } else {
      Piece shifted{b.begin + m, b.end + m};
      moveCut(ch, a, shifted);
      // A cut moved back over the chain's start leaves the first piece wrapping past the end.
      b = shifted.begin >= m ? Piece{shifted.begin - m, b.end} : shifted;
    }
  }

  std::vector<Line> lines(np);
  std::vector<Vec2> start(np), end(np);
  for (std::size_t i = 0; i < np; ++i) {
    lines[i] = ch.fit(pieces[i]);
    start[i] = lines[i].project(ch.vertex(pieces[i].begin));
    end[i] = lines[i].project(ch.vertex(pieces[i].end));
  }
  // Corners: consecutive kept pieces with at most 3 * min_cells faces of dropped pieces between them
  // (a bump or a missed cell in the corner) end at the crossing of their lines when it is within
  // kMaxCornerShift cells of the chain between them.
  constexpr double kMaxCornerShift = 2.0;
  const long max_corner_gap = 3L * o.min_cells;
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < np; ++i)
    if (pieces[i].size() >= o.min_cells && (end[i] - start[i]).norm() * g.resolution >= o.min_length) kept.push_back(i);
  const std::size_t corners = ch.closed() && kept.size() >= 2 ? kept.size() : kept.empty() ? 0 : kept.size() - 1;
  for (std::size_t k = 0; k < corners; ++k) {
    const std::size_t i = kept[k], j = kept[(k + 1) % kept.size()];
    const long from = pieces[i].end;
    long to = pieces[j].begin;
    if (to < from) to += m;  // across the start of a closed chain
    if (to - from > max_corner_gap) continue;
    Vec2 x;
    if (!crossing(lines[i], lines[j], x)) continue;
    bool near = false;
    for (long v = from; v <= to && !near; ++v) near = (x - ch.vertex(v)).norm() <= kMaxCornerShift;
    if (near) end[i] = start[j] = x;
  }
  for (const std::size_t i : kept) {
    const Segment s{g.origin + g.resolution * start[i], g.origin + g.resolution * end[i]};
    if (s.length() >= o.min_length) out.push_back(s);
  }
}

}  // namespace

void VectorizeOptions::validate() const {
  auto fail = [](const std::string& what) { throw InvalidArgument("vectorize: " + what); };
  if (!std::isfinite(min_length) || min_length < 0.0)
    fail("min_length must be a non-negative number of metres, got " + std::to_string(min_length));
  if (!std::isfinite(max_line_distance) || max_line_distance <= 0.0)
    fail("max_line_distance must be a positive number of cells, got " + std::to_string(max_line_distance));
  if (!std::isfinite(max_angle_difference) || max_angle_difference <= 0.0 || max_angle_difference > std::numbers::pi)
    fail("max_angle_difference must lie in (0, pi] radians, got " + std::to_string(max_angle_difference));
  if (min_cells < 2) fail("min_cells must be at least 2, got " + std::to_string(min_cells));
}

std::vector<Segment> vectorizeGrid(const OccupancyGrid& grid, const VectorizeOptions& options) {
  grid.validate();
  options.validate();
  std::vector<Segment> out;
  if (grid.empty()) return out;

  const Raster r(grid, options);
  std::vector<std::uint8_t> visited(r.size(), 0);  // a bit per side
  auto seen = [&](std::int64_t f) { return (visited[static_cast<std::size_t>(f >> 2)] >> (f & 3)) & 1; };
  std::vector<std::int64_t> faces;
  for (long y = 0; y < grid.height; ++y)
    for (long x = 0; x < grid.width; ++x) {
      const long c = r.index(x, y);
      if (!r.obstacle(c)) continue;
      for (int s = 0; s < 4; ++s) {
        const std::int64_t f0 = Raster::code(c, s);
        if (!r.free(c + r.offset(s)) || seen(f0)) continue;
        // Back to the start of f0's chain; a closed chain starts at f0, its first face in scan order.
        std::int64_t start = f0;
        bool closed = false;
        for (std::int64_t p = r.predecessor(f0); p >= 0; p = r.predecessor(p)) {
          if (p == f0) {
            closed = true;
            start = f0;
            break;
          }
          start = p;
        }
        faces.clear();
        long lo_x = x, hi_x = x, lo_y = y, hi_y = y;
        for (std::int64_t f = start; f >= 0;) {
          faces.push_back(f);
          visited[static_cast<std::size_t>(f >> 2)] |= static_cast<std::uint8_t>(1u << (f & 3));
          const long cx = r.cellX(static_cast<long>(f >> 2)), cy = r.cellY(static_cast<long>(f >> 2));
          lo_x = std::min(lo_x, cx), hi_x = std::max(hi_x, cx), lo_y = std::min(lo_y, cy), hi_y = std::max(hi_y, cy);
          f = r.successor(f);
          if (f == start) break;
        }
        // Most chains of a real grid are the loops around specks: too small to hold a segment.
        const double extent = std::hypot(static_cast<double>(hi_x - lo_x + 1), static_cast<double>(hi_y - lo_y + 1));
        if (static_cast<long>(faces.size()) < options.min_cells || extent * grid.resolution < options.min_length) continue;
        vectorizeChain(Chain(r, faces, closed, grid.resolution), options, grid, out);
      }
    }
  return out;
}

}  // namespace selfloc
