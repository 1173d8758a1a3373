// Split-and-merge line extraction from one laser scan (paper section 4: a scan becomes a partial map, a
// set of segments; corners formed by consecutive segments are what two partial maps are aligned on, so
// the lines must be accurate and must split exactly where one wall ends and the next begins).
//
// Every line is an orthogonal (total least squares) regression: the centroid and the major eigenvector
// of the 2x2 scatter matrix, in closed form. The smaller eigenvalue is the sum of squared perpendicular
// distances, so with prefix sums of (1, x, y, xx, xy, yy) over the scan the fit and the residual of any
// run of consecutive points cost O(1); the boundary search and the leave-one-out tests below rely on it.
#include "sensors/laser/segment_extraction.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>

#include "engine/error.h"

namespace selfloc::laser {
namespace {

struct Point {
  double x = 0.0, y = 0.0;
};

// One valid ray: its end point in the robot frame, its range, its split threshold and its ray index.
struct RayPoint {
  Point p;
  double threshold = 0.0;  // split_distance + split_distance_per_metre * range (metres)
  std::uint32_t ray = 0;
  std::uint32_t run = 0;   // runs of consecutive valid rays without a range discontinuity
};

// Raw moments of a point set; differences of prefix sums give those of any index range.
struct Moments {
  double n = 0.0, x = 0.0, y = 0.0, xx = 0.0, xy = 0.0, yy = 0.0;

  Moments operator-(const Moments& o) const {
    return {n - o.n, x - o.x, y - o.y, xx - o.xx, xy - o.xy, yy - o.yy};
  }
  void add(const Point& p) {
    n += 1.0;
    x += p.x;
    y += p.y;
    xx += p.x * p.x;
    xy += p.x * p.y;
    yy += p.y * p.y;
  }
};

// A fitted line: a point on it (the centroid), the unit direction and the sum of squared perpendicular
// distances of the points it was fitted to.
struct Line {
  Point c;
  Point d{1.0, 0.0};
  double sse = 0.0;

  double distance(const Point& p) const { return std::abs(d.x * (p.y - c.y) - d.y * (p.x - c.x)); }
  Point project(const Point& p) const {
    const double t = d.x * (p.x - c.x) + d.y * (p.y - c.y);
    return {c.x + t * d.x, c.y + t * d.y};
  }
};

// Closed-form orthogonal regression from central second moments: the major axis angle phi satisfies
// (cos 2phi, sin 2phi) ~ ((sxx - syy) / 2, sxy); half-angle formulas avoid atan2/cos/sin.
Line lineFromCentral(double cx, double cy, double sxx, double syy, double sxy) {
  Line line;
  line.c = {cx, cy};
  const double half_diff = 0.5 * (sxx - syy);
  const double h = std::sqrt(half_diff * half_diff + sxy * sxy);  // (lambda_max - lambda_min) / 2
  line.sse = std::max(0.0, 0.5 * (sxx + syy) - h);
  if (h > 1e-300) {
    const double cos2 = half_diff / h;
    line.d = {std::sqrt(std::max(0.0, 0.5 * (1.0 + cos2))),
              std::copysign(std::sqrt(std::max(0.0, 0.5 * (1.0 - cos2))), sxy)};
  }
  return line;
}

Line fitMoments(const Moments& m) {
  const double cx = m.x / m.n, cy = m.y / m.n;
  return lineFromCentral(cx, cy, std::max(0.0, m.xx - m.x * cx), std::max(0.0, m.yy - m.y * cy),
                         m.xy - m.x * cy);
}

// Residual (sum of squared perpendicular distances) only: the boundary search's cost.
double sseOf(const Moments& m) {
  const double cx = m.x / m.n, cy = m.y / m.n;
  const double sxx = m.xx - m.x * cx, syy = m.yy - m.y * cy, sxy = m.xy - m.x * cy;
  const double half_diff = 0.5 * (sxx - syy);
  return std::max(0.0, 0.5 * (sxx + syy) - std::sqrt(half_diff * half_diff + sxy * sxy));
}

// A half-open range [begin, end) of indices into the valid points, all in one run.
struct Piece {
  std::uint32_t begin = 0, end = 0;
  std::uint32_t size() const { return end - begin; }
};

// Scratch memory reused across calls on the same thread: no allocation per scan once warm.
struct Workspace {
  std::vector<RayPoint> points;
  std::vector<Moments> prefix;  // prefix[i] = moments of points [0, i)
  std::vector<Piece> pieces, merged, stack;
  struct Kept {
    Piece piece;
    Line line;
  };
  std::vector<Kept> kept;

  Moments moments(std::uint32_t b, std::uint32_t e) const { return prefix[e] - prefix[b]; }
  Moments moments(const Piece& p) const { return moments(p.begin, p.end); }
};

// The valid rays' end points in the robot frame, grouped into runs. The ray direction cos/sin come from
// the angle-addition recurrence (exact values every 32 rays keep its rounding drift below 1e-14), which
// saves a cos and a sin per ray.
void collectPoints(const LaserScan& scan, const SegmentExtractionOptions& opt, Workspace& ws) {
  ws.points.clear();
  const std::size_t n = scan.size();
  const double ci = std::cos(scan.angle_increment), si = std::sin(scan.angle_increment);
  const double tx = scan.laser_offset.x, ty = scan.laser_offset.y;
  const double spacing_per_metre = opt.break_distance_factor * std::abs(scan.angle_increment);
  double c = 0.0, s = 0.0;
  double prev_range = 0.0;
  std::uint32_t run = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (k % 32 == 0) {
      const double a = scan.angle(k) + scan.laser_offset.theta;
      c = std::cos(a);
      s = std::sin(a);
    } else {
      const double c_next = c * ci - s * si;
      s = s * ci + c * si;
      c = c_next;
    }
    if (!scan.valid(k)) continue;
    const double r = scan.ranges[k];
    RayPoint rp;
    rp.p = {tx + r * c, ty + r * s};
    rp.threshold = opt.split_distance + opt.split_distance_per_metre * r;
    rp.ray = static_cast<std::uint32_t>(k);
    if (!ws.points.empty()) {
      const RayPoint& q = ws.points.back();
      const double dx = rp.p.x - q.p.x, dy = rp.p.y - q.p.y;
      const double limit = std::max(opt.break_distance, spacing_per_metre * std::min(r, prev_range));
      // A run ends at an invalid ray (a gap) or where consecutive points jump: an occlusion edge.
      if (q.ray + 1 != rp.ray || dx * dx + dy * dy > limit * limit) ++run;
    }
    rp.run = run;
    prev_range = r;
    ws.points.push_back(rp);
  }
  ws.prefix.resize(ws.points.size() + 1);
  ws.prefix[0] = Moments{};
  for (std::size_t i = 0; i < ws.points.size(); ++i) {
    ws.prefix[i + 1] = ws.prefix[i];
    ws.prefix[i + 1].add(ws.points[i].p);
  }
}

// Iterative end-point fit over one run [begin, end): split at the point farthest from the chord while it
// lies beyond its threshold. An explicit stack (left half on top) emits the pieces in scan order and
// keeps a long zig-zag scan from exhausting the call stack.
void splitRun(std::uint32_t begin, std::uint32_t end, Workspace& ws) {
  const auto& pts = ws.points;
  ws.stack.clear();
  ws.stack.push_back({begin, end});
  while (!ws.stack.empty()) {
    const Piece piece = ws.stack.back();
    ws.stack.pop_back();
    if (piece.size() >= 3) {
      const Point& p = pts[piece.begin].p;
      const Point& q = pts[piece.end - 1].p;
      const double dx = q.x - p.x, dy = q.y - p.y;
      const double len = std::sqrt(dx * dx + dy * dy);
      std::uint32_t far = piece.begin;
      double far_distance = -1.0;
      for (std::uint32_t k = piece.begin + 1; k + 1 < piece.end; ++k) {
        const double ex = pts[k].p.x - p.x, ey = pts[k].p.y - p.y;
        // Perpendicular distance to the chord (or distance to p when the chord degenerates).
        const double d = len > 1e-12 ? std::abs(dx * ey - dy * ex) / len : std::sqrt(ex * ex + ey * ey);
        if (d > far_distance) {
          far_distance = d;
          far = k;
        }
      }
      if (far_distance > pts[far].threshold) {
        // The farthest point (a corner, for two walls) goes left; settleBoundaries decides who owns it.
        ws.stack.push_back({far + 1, piece.end});
        ws.stack.push_back({piece.begin, far + 1});
        continue;
      }
    }
    ws.pieces.push_back(piece);
  }
}

bool allWithinThreshold(const Workspace& ws, const Line& line, std::uint32_t begin, std::uint32_t end) {
  for (std::uint32_t k = begin; k < end; ++k)
    if (line.distance(ws.points[k].p) > ws.points[k].threshold) return false;
  return true;
}

constexpr std::uint32_t kMinSide = 3;  // fewer points fit a line exactly: no evidence for a boundary
constexpr std::uint32_t kWindow = 8;   // how far (points) a boundary may move from where the split put it

// A piece that would be output: enough points and long enough. Only such pieces pull points to them.
bool isAnchor(const SegmentExtractionOptions& opt, const Workspace& ws, const Piece& p) {
  if (p.size() < std::max<std::size_t>({opt.min_points, kMinSide, 2})) return false;
  const Point& a = ws.points[p.begin].p;
  const Point& b = ws.points[p.end - 1].p;
  return (b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y) >= opt.min_length * opt.min_length;
}

// Two anchors a and b of one run, b after a with at most a few points of small pieces between: put one
// boundary where the two orthogonal-regression lines fit [a.begin, b.end) best (smallest total residual,
// O(1) per candidate from the prefix sums), the small pieces vanishing. Near a corner the points sit
// close to both walls and the chord split only picked the farthest point, often one or two rays off, and
// noise can leave a few corner points as a piece of their own. Refused (false) when a point that changes
// hands lies beyond its threshold from its new line. Without points between, a move must gain 1e-8 m^2
// so that rounding never decides a tie.
bool settleBoundary(const Workspace& ws, Piece& a, Piece& b) {
  constexpr double kMinGain = 1e-8;
  const std::uint32_t lo = std::max(a.begin + kMinSide, a.end > kWindow ? a.end - kWindow : 0u);
  const std::uint32_t hi = std::min(b.end - kMinSide, b.begin + kWindow);
  std::uint32_t best = a.end;
  double best_cost = std::numeric_limits<double>::infinity();
  if (a.end == b.begin) best_cost = sseOf(ws.moments(a)) + sseOf(ws.moments(b)) - kMinGain;
  for (std::uint32_t m = lo; m <= hi; ++m) {
    if (a.end == b.begin && m == a.end) continue;
    const double cost = sseOf(ws.moments(a.begin, m)) + sseOf(ws.moments(m, b.end));
    if (cost < best_cost) {
      best_cost = cost;
      best = m;
    }
  }
  if (!std::isfinite(best_cost)) return false;
  const std::uint32_t changed_begin = std::min(best, a.end), changed_end = std::max(best, b.begin);
  if (changed_begin < best && !allWithinThreshold(ws, fitMoments(ws.moments(a.begin, best)), changed_begin, best))
    return false;
  if (best < changed_end && !allWithinThreshold(ws, fitMoments(ws.moments(best, b.end)), best, changed_end))
    return false;
  a.end = b.begin = best;
  return true;
}

void settleBoundaries(const SegmentExtractionOptions& opt, Workspace& ws) {
  constexpr std::uint32_t kMaxAbsorbed = 2 * kWindow;
  ws.merged.clear();
  std::size_t last_anchor = SIZE_MAX;  // index into ws.merged
  for (const Piece& piece : ws.pieces) {
    const bool anchor = isAnchor(opt, ws, piece);
    if (anchor && last_anchor != SIZE_MAX) {
      Piece& a = ws.merged[last_anchor];
      Piece b = piece;
      if (ws.points[a.begin].run == ws.points[b.begin].run && b.begin - a.end <= kMaxAbsorbed &&
          settleBoundary(ws, a, b)) {
        ws.merged.resize(last_anchor + 1);  // the small pieces between are absorbed
        ws.merged.push_back(b);
        last_anchor = ws.merged.size() - 1;
        continue;
      }
    }
    ws.merged.push_back(piece);
    if (anchor) last_anchor = ws.merged.size() - 1;
  }
  ws.pieces.swap(ws.merged);
}

// Merge step: neighbours of one run whose directions differ less than merge_angle and whose joint line
// keeps every point within its threshold become one piece. Pieces of a single point (outliers the
// split cut off) stay apart.
void mergePieces(const SegmentExtractionOptions& opt, Workspace& ws) {
  ws.merged.clear();
  const double max_sin = std::sin(opt.merge_angle);
  for (const Piece& next : ws.pieces) {
    if (!ws.merged.empty()) {
      Piece& cur = ws.merged.back();
      if (cur.end == next.begin && ws.points[cur.begin].run == ws.points[next.begin].run &&
          cur.size() >= 2 && next.size() >= 2) {
        const Line la = fitMoments(ws.moments(cur)), lb = fitMoments(ws.moments(next));
        const double sin_angle = std::abs(la.d.x * lb.d.y - la.d.y * lb.d.x);
        if (sin_angle < max_sin) {
          const Line joint = fitMoments(ws.moments(cur.begin, next.end));
          if (allWithinThreshold(ws, joint, cur.begin, next.end)) {
            cur.end = next.end;
            continue;
          }
        }
      }
    }
    ws.merged.push_back(next);
  }
  ws.pieces.swap(ws.merged);
}

// A mixed return at a depth edge (the beam half on the near object, half on the far one) reads a range in
// between: when it lands close enough to a line not to be split off, it still tilts the line through
// its lever arm at the end. Drop end points far from the line through the remaining points.
void trimEnds(const SegmentExtractionOptions& opt, Workspace& ws) {
  if (!(opt.end_outlier_distance > 0.0)) return;
  constexpr int kMaxPerEnd = 2;
  constexpr std::uint32_t kMinRemaining = 3;
  auto isOutlier = [&](std::uint32_t k, std::uint32_t b, std::uint32_t e) {
    const Moments rest = ws.moments(b, e);
    const Line line = fitMoments(rest);
    const double rms = std::sqrt(line.sse / rest.n);
    return line.distance(ws.points[k].p) > std::max(opt.end_outlier_distance, 3.0 * rms);
  };
  for (Piece& p : ws.pieces) {
    for (int t = 0; t < kMaxPerEnd && p.size() > kMinRemaining; ++t) {
      if (!isOutlier(p.begin, p.begin + 1, p.end)) break;
      ++p.begin;
    }
    for (int t = 0; t < kMaxPerEnd && p.size() > kMinRemaining; ++t) {
      if (!isOutlier(p.end - 1, p.begin, p.end - 1)) break;
      --p.end;
    }
  }
}

// The final line of a piece, fitted directly from its points (centroid first, then central moments) so
// that no prefix-sum cancellation reaches the output; oriented from the first point to the last.
Line fitPoints(const Workspace& ws, const Piece& piece) {
  double cx = 0.0, cy = 0.0;
  for (std::uint32_t k = piece.begin; k < piece.end; ++k) {
    cx += ws.points[k].p.x;
    cy += ws.points[k].p.y;
  }
  const double n = piece.size();
  cx /= n;
  cy /= n;
  double sxx = 0.0, syy = 0.0, sxy = 0.0;
  for (std::uint32_t k = piece.begin; k < piece.end; ++k) {
    const double ex = ws.points[k].p.x - cx, ey = ws.points[k].p.y - cy;
    sxx += ex * ex;
    syy += ey * ey;
    sxy += ex * ey;
  }
  Line line = lineFromCentral(cx, cy, sxx, syy, sxy);
  const Point& first = ws.points[piece.begin].p;
  const Point& last = ws.points[piece.end - 1].p;
  if (line.d.x * (last.x - first.x) + line.d.y * (last.y - first.y) < 0.0) line.d = {-line.d.x, -line.d.y};
  return line;
}

Vec2 toVec(const Point& p) { return {p.x, p.y}; }
double distance(const Point& p, const Point& q) {
  return std::sqrt((p.x - q.x) * (p.x - q.x) + (p.y - q.y) * (p.y - q.y));
}

// Two neighbouring segments of one run meet at a corner that lies between the last ray on the first
// wall and the first ray on the second: put both end points on the crossing of the two lines when it is
// that close (see SegmentExtractionOptions::corner_snap_distance). Corners are what two partial maps are
// aligned on (paper section 4), so their end points should be the corner, not a ray spacing short of it.
void snapCorners(const SegmentExtractionOptions& opt, const Workspace& ws, std::vector<ScanSegment>& out) {
  if (!(opt.corner_snap_distance >= 0.0)) return;
  constexpr std::uint32_t kMaxDroppedBetween = 4;  // trimEnds drops up to 2 per end
  for (std::size_t i = 0; i + 1 < out.size(); ++i) {
    const auto& ka = ws.kept[i];
    const auto& kb = ws.kept[i + 1];
    if (ws.points[ka.piece.begin].run != ws.points[kb.piece.begin].run) continue;
    if (kb.piece.begin - ka.piece.end > kMaxDroppedBetween) continue;
    const Line& la = ka.line;
    const Line& lb = kb.line;
    const double denom = la.d.x * lb.d.y - la.d.y * lb.d.x;
    if (std::abs(denom) < 1e-9) continue;  // parallel: no corner
    const double wx = lb.c.x - la.c.x, wy = lb.c.y - la.c.y;
    const double t = (wx * lb.d.y - wy * lb.d.x) / denom;
    const Vec2 corner(la.c.x + t * la.d.x, la.c.y + t * la.d.y);
    Segment& sa = out[i].segment;
    Segment& sb = out[i + 1].segment;
    // The next ray on a wall past its end point would have landed beyond the corner, so a true corner
    // lies within one point spacing (the distance to the neighbour on the same segment) of each facing
    // end. At an occlusion edge inside a run the crossing of the two lines lies farther out on at least
    // one of them: a corner nobody saw.
    const double reach_a = distance(ws.points[ka.piece.end - 1].p, ws.points[ka.piece.end - 2].p);
    const double reach_b = distance(ws.points[kb.piece.begin].p, ws.points[kb.piece.begin + 1].p);
    if ((corner - sa.b).norm() > reach_a + opt.corner_snap_distance ||
        (corner - sb.a).norm() > reach_b + opt.corner_snap_distance)
      continue;
    if ((corner - sa.a).norm() < opt.min_length || (sb.b - corner).norm() < opt.min_length) continue;
    // Neither segment may flip: the corner must stay ahead of a's start and behind b's end.
    if ((corner - sa.a).dot(toVec(la.d)) <= 0.0 || (sb.b - corner).dot(toVec(lb.d)) <= 0.0) continue;
    sa.b = corner;
    sb.a = corner;
  }
}

void requireFinite(double v, const char* what) {
  if (!std::isfinite(v)) throw InvalidArgument(std::string("laser scan: ") + what + " is not finite");
}

void requireNonNegative(double v, const char* name) {
  if (!(v >= 0.0) || !std::isfinite(v))
    throw InvalidArgument(std::string("segment extraction: ") + name + " must be finite and >= 0, got " +
                          std::to_string(v));
}

}  // namespace

void SegmentExtractionOptions::validate() const {
  requireNonNegative(split_distance, "split_distance");
  requireNonNegative(split_distance_per_metre, "split_distance_per_metre");
  requireNonNegative(break_distance, "break_distance");
  requireNonNegative(break_distance_factor, "break_distance_factor");
  requireNonNegative(min_length, "min_length");
  requireNonNegative(end_outlier_distance, "end_outlier_distance");
  if (!(merge_angle >= 0.0 && merge_angle <= std::numbers::pi / 2))
    throw InvalidArgument("segment extraction: merge_angle must be in [0, pi/2] radians, got " +
                          std::to_string(merge_angle));
  if (std::isnan(corner_snap_distance) || std::isinf(corner_snap_distance))
    throw InvalidArgument("segment extraction: corner_snap_distance must be finite");
}

std::vector<ScanSegment> extractScanSegments(const LaserScan& scan, const SegmentExtractionOptions& options) {
  options.validate();
  requireFinite(scan.angle_min, "angle_min");
  requireFinite(scan.angle_increment, "angle_increment");
  requireFinite(scan.laser_offset.x, "laser_offset.x");
  requireFinite(scan.laser_offset.y, "laser_offset.y");
  requireFinite(scan.laser_offset.theta, "laser_offset.theta");
  if (scan.size() > UINT32_MAX - 1) throw InvalidArgument("laser scan: too many rays");

  thread_local Workspace ws;
  collectPoints(scan, options, ws);
  ws.pieces.clear();
  const auto count = static_cast<std::uint32_t>(ws.points.size());
  for (std::uint32_t b = 0; b < count;) {
    std::uint32_t e = b + 1;
    while (e < count && ws.points[e].run == ws.points[b].run) ++e;
    splitRun(b, e, ws);
    b = e;
  }
  // Boundaries are settled before the merge (so the merge tests fair lines) and after it (a merged
  // piece's line has changed, so points at its ends may now prefer its neighbour).
  settleBoundaries(options, ws);
  mergePieces(options, ws);
  settleBoundaries(options, ws);
  trimEnds(options, ws);

  std::vector<ScanSegment> out;
  out.reserve(ws.pieces.size());
  ws.kept.clear();
  const std::size_t min_points = std::max<std::size_t>(options.min_points, 2);
  for (const Piece& piece : ws.pieces) {
    if (piece.size() < min_points) continue;
    const Line line = fitPoints(ws, piece);
    ScanSegment s;
    s.segment = {toVec(line.project(ws.points[piece.begin].p)), toVec(line.project(ws.points[piece.end - 1].p))};
    if (s.segment.length() < options.min_length) continue;
    s.first_ray = ws.points[piece.begin].ray;
    s.last_ray = ws.points[piece.end - 1].ray;
    s.points = piece.size();
    s.rms = std::sqrt(line.sse / piece.size());
    out.push_back(s);
    ws.kept.push_back({piece, line});
  }
  snapCorners(options, ws, out);
  return out;
}

PartialMap extractPartialMap(const LaserScan& scan, const SegmentExtractionOptions& options) {
  PartialMap map;
  map.stamp = scan.stamp;
  for (const ScanSegment& s : extractScanSegments(scan, options)) map.segments.push_back(s.segment);
  // Free space: every valid ray saw empty space up to its return. Invalid rays (max-range sentinels
  // included) say nothing: a missed return is not evidence of emptiness out to the range limit.
  FreeSpace& f = map.free_space;
  f.sensor = scan.laser_offset;
  f.angle_min = scan.angle_min;
  f.angle_increment = scan.angle_increment;
  f.range.resize(scan.size());
  for (std::size_t k = 0; k < scan.size(); ++k)
    f.range[k] = scan.valid(k) ? static_cast<float>(scan.ranges[k]) : 0.0f;
  return map;
}

}  // namespace selfloc::laser
