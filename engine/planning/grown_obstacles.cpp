#include "engine/planning/grown_obstacles.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "engine/error.h"

namespace selfloc::planning {
namespace {
double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }
}  // namespace

ConvexPiece ConvexPiece::fromPoints(std::vector<Vec2> pts) {
  // Drop repeated points (a zero-length side has no normal).
  std::vector<Vec2> p;
  for (const Vec2& q : pts)
    if (p.empty() || (q - p.back()).norm() > 1e-12) p.push_back(q);
  while (p.size() > 1 && (p.front() - p.back()).norm() <= 1e-12) p.pop_back();
  if (p.size() < 3) throw InvalidArgument("ConvexPiece: fewer than 3 distinct points");
  ConvexPiece c;
  c.points = std::move(p);
  const std::size_t n = c.points.size();
  c.lo = c.hi = c.points[0];
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2& a = c.points[i];
    const Vec2& b = c.points[(i + 1) % n];
    if (!a.allFinite()) throw InvalidArgument("ConvexPiece: non-finite point");
    const Vec2 d = (b - a).normalized();
    const Vec2 nrm(-d.y(), d.x());  // left of a -> b: inside of a counter-clockwise polygon
    c.normal.push_back(nrm);
    c.offset.push_back(nrm.dot(a));
    c.lo = c.lo.cwiseMin(a);
    c.hi = c.hi.cwiseMax(a);
  }
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = 0; k < n; ++k)
      if (c.normal[i].dot(c.points[k]) < c.offset[i] - 1e-9)
        throw InvalidArgument("ConvexPiece: points are not a convex counter-clockwise polygon");
  return c;
}

double ConvexPiece::depth(const Vec2& x) const {
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < normal.size(); ++i) d = std::min(d, normal[i].dot(x) - offset[i]);
  return d;
}

GrownObstacles growObstacles(const std::vector<Ring>& rings, const GrowOptions& options) {
  options.validate();
  GrownObstacles g;
  const double r = options.robot_width_m / 2;
  g.radius_m = r;
  // The rectangles reach this far past their side's ends, so that they overlap the sectors and the
  // neighbouring rectangles instead of meeting them along a line a segment could slip through.
  const double overlap = 1e-6;
  for (const Ring& ring : rings) {
    const std::size_t n = ring.points.size();
    if (n < 3) continue;
    for (const Vec2& p : ring.points)
      if (!p.allFinite()) throw InvalidArgument("growObstacles: non-finite ring point");
    std::vector<Vec2> t(n);  // unit direction of side i (point i -> i+1)
    std::vector<bool> ok(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec2 d = ring.points[(i + 1) % n] - ring.points[i];
      ok[i] = d.norm() > 1e-12;
      t[i] = ok[i] ? Vec2(d / d.norm()) : Vec2(1, 0);
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (!ok[i]) continue;
      const Vec2& a = ring.points[i];
      const Vec2& b = ring.points[(i + 1) % n];
      const Vec2 free(t[i].y(), -t[i].x());  // the obstacle is on the left: free space on the right
      const Vec2 a0 = a - overlap * t[i], b0 = b + overlap * t[i];
      // Counter-clockwise: a0, a0 + r free, b0 + r free, b0 (free is to the right of a -> b).
      g.pieces.push_back(ConvexPiece::fromPoints({a0, a0 + r * free, b0 + r * free, b0}));
    }
    for (std::size_t i = 0; i < n; ++i) {
      // Corner at point i between side i-1 (in) and side i (out).
      const std::size_t in = (i + n - 1) % n;
      if (!ok[in] || !ok[i]) continue;
      const double turn = std::atan2(cross(t[in], t[i]), t[in].dot(t[i]));  // > 0: convex (left turn)
      if (!(turn > 1e-9)) continue;
      const Vec2& v = ring.points[i];
      const Vec2 n1(t[in].y(), -t[in].x());
      const double a1 = std::atan2(n1.y(), n1.x());
      const int k = std::max(1, static_cast<int>(std::ceil(turn / options.max_arc_step_rad - 1e-9)));
      const double step = turn / k;
      const double reach = r / std::cos(step / 2);
      std::vector<Vec2> pts;
      pts.push_back(v);
      pts.push_back(v + r * n1);
      for (int j = 0; j < k; ++j) {
        const double a = a1 + (j + 0.5) * step;
        pts.push_back(v + reach * Vec2(std::cos(a), std::sin(a)));
      }
      const double a2 = a1 + turn;
      pts.push_back(v + r * Vec2(std::cos(a2), std::sin(a2)));
      const std::size_t piece = g.pieces.size();
      g.pieces.push_back(ConvexPiece::fromPoints(pts));
      for (int j = 0; j < k; ++j)
        g.vertices.push_back({pts[static_cast<std::size_t>(j) + 2], pts[static_cast<std::size_t>(j) + 1],
                              pts[static_cast<std::size_t>(j) + 3], piece});
    }
  }
  return g;
}

void append(GrownObstacles& a, const GrownObstacles& b) {
  const std::size_t shift = a.pieces.size();
  a.pieces.insert(a.pieces.end(), b.pieces.begin(), b.pieces.end());
  for (GrownVertex v : b.vertices) {
    v.piece += shift;
    a.vertices.push_back(v);
  }
  a.radius_m = std::max(a.radius_m, b.radius_m);
}

}  // namespace selfloc::planning
