#include "engine/planning/visibility_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "engine/error.h"

namespace selfloc::planning {
namespace {
double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }
}  // namespace

VisibilityPlanner::VisibilityPlanner(GrownObstacles obstacles, const VisibilityOptions& options, int threads)
    : obstacles_(std::move(obstacles)), options_(options) {
  options_.validate();
  if (threads < 0) throw InvalidArgument("VisibilityPlanner: threads must be >= 0");
  arena_ = threads == 0 ? std::make_unique<tbb::task_arena>() : std::make_unique<tbb::task_arena>(threads);
  threads_ = arena_->max_concurrency();
  if (obstacles_.vertices.size() >= std::numeric_limits<std::uint32_t>::max())
    throw InvalidArgument("VisibilityPlanner: too many vertices");
  index_ = PieceIndex(&obstacles_.pieces, options_.bucket_m, options_.contact_tolerance_m);
  alive_.assign(obstacles_.vertices.size(), false);
  for (std::size_t v = 0; v < obstacles_.vertices.size(); ++v)
    alive_[v] = index_.depth(obstacles_.vertices[v].p, obstacles_.vertices[v].piece) <= options_.contact_tolerance_m;
  adj_.assign(obstacles_.vertices.size(), {});
  connect(0);
}

bool VisibilityPlanner::tangentAt(std::size_t v, const Vec2& d) const {
  // The line through the vertex along d is tangent when it does not separate the vertex's two sides.
  const GrownVertex& g = obstacles_.vertices[v];
  const Vec2 a = g.prev - g.p, b = g.next - g.p;
  const double dn = d.norm();
  if (dn <= 0) return false;
  const double s1 = cross(d, a) / (dn * a.norm()), s2 = cross(d, b) / (dn * b.norm());
  constexpr double e = 1e-9;
  return !((s1 > e && s2 < -e) || (s1 < -e && s2 > e));
}

bool VisibilityPlanner::edgeUsable(std::size_t i, std::size_t j, PieceIndex::Scratch& s) const {
  const Vec2& a = obstacles_.vertices[i].p;
  const Vec2& b = obstacles_.vertices[j].p;
  const Vec2 d = b - a;
  if (d.norm() <= 1e-12) return false;
  if (!tangentAt(i, d) || !tangentAt(j, -d)) return false;
  return !index_.segmentBlocked(a, b, s);
}

void VisibilityPlanner::connect(std::size_t first_new) {
  const std::size_t n = obstacles_.vertices.size();
  std::vector<std::vector<std::uint32_t>> found(n);
  tbb::enumerable_thread_specific<PieceIndex::Scratch> scratch;
  arena_->execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 16), [&](const tbb::blocked_range<std::size_t>& r) {
      PieceIndex::Scratch& s = scratch.local();
      for (std::size_t i = r.begin(); i < r.end(); ++i) {
        if (!alive_[i]) continue;
        for (std::size_t j = std::max(i + 1, first_new); j < n; ++j)
          if (alive_[j] && edgeUsable(i, j, s)) found[i].push_back(static_cast<std::uint32_t>(j));
      }
    });
  });
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t j : found[i]) {
      const double len = (obstacles_.vertices[j].p - obstacles_.vertices[i].p).norm();
      adj_[i].push_back({j, len});
      adj_[j].push_back({static_cast<std::uint32_t>(i), len});
    }
}

void VisibilityPlanner::addObstacles(const GrownObstacles& more) {
  if (more.pieces.empty()) return;
  const std::size_t first_piece = obstacles_.pieces.size();
  const std::size_t first_vertex = obstacles_.vertices.size();
  if (first_vertex + more.vertices.size() >= std::numeric_limits<std::uint32_t>::max())
    throw InvalidArgument("VisibilityPlanner: too many vertices");
  append(obstacles_, more);
  index_.indexFrom(first_piece);
  const double tol = options_.contact_tolerance_m;
  Vec2 lo = obstacles_.pieces[first_piece].lo, hi = obstacles_.pieces[first_piece].hi;
  for (std::size_t k = first_piece; k < obstacles_.pieces.size(); ++k) {
    lo = lo.cwiseMin(obstacles_.pieces[k].lo);
    hi = hi.cwiseMax(obstacles_.pieces[k].hi);
  }
  // Vertices the new pieces cover.
  for (std::size_t v = 0; v < first_vertex; ++v) {
    if (!alive_[v]) continue;
    const Vec2& p = obstacles_.vertices[v].p;
    if (p.x() < lo.x() || p.y() < lo.y() || p.x() > hi.x() || p.y() > hi.y()) continue;
    for (std::size_t k = first_piece; k < obstacles_.pieces.size(); ++k) {
      const ConvexPiece& c = obstacles_.pieces[k];
      if (p.x() < c.lo.x() || p.x() > c.hi.x() || p.y() < c.lo.y() || p.y() > c.hi.y()) continue;
      if (c.depth(p) > tol) {
        alive_[v] = false;
        break;
      }
    }
  }
  // Edges through the new pieces (tested as (lower id, higher id), the way the build tests them).
  const auto blocked = [&](std::size_t i, std::size_t j) {
    const Vec2& a = obstacles_.vertices[std::min(i, j)].p;
    const Vec2& b = obstacles_.vertices[std::max(i, j)].p;
    if (std::max(a.x(), b.x()) < lo.x() || std::min(a.x(), b.x()) > hi.x() || std::max(a.y(), b.y()) < lo.y() ||
        std::min(a.y(), b.y()) > hi.y())
      return false;
    for (std::size_t k = first_piece; k < obstacles_.pieces.size(); ++k) {
      const ConvexPiece& c = obstacles_.pieces[k];
      if (std::max(a.x(), b.x()) < c.lo.x() || std::min(a.x(), b.x()) > c.hi.x() ||
          std::max(a.y(), b.y()) < c.lo.y() || std::min(a.y(), b.y()) > c.hi.y())
        continue;
      if (segmentEntersPiece(c, a, b, tol)) return true;
    }
    return false;
  };
  for (std::size_t v = 0; v < first_vertex; ++v) {
    if (!alive_[v]) {
      adj_[v].clear();
      continue;
    }
    auto& list = adj_[v];
    list.erase(std::remove_if(list.begin(), list.end(),
                              [&](const Edge& e) { return !alive_[e.to] || blocked(v, e.to); }),
               list.end());
  }
  // The new vertices, unless a piece (old or new) covers them, joined to everything.
  alive_.resize(obstacles_.vertices.size(), false);
  adj_.resize(obstacles_.vertices.size());
  for (std::size_t v = first_vertex; v < obstacles_.vertices.size(); ++v)
    alive_[v] = index_.depth(obstacles_.vertices[v].p, obstacles_.vertices[v].piece) <= tol;
  connect(first_vertex);
}

bool VisibilityPlanner::segmentFree(const Vec2& a, const Vec2& b) const {
  PieceIndex::Scratch s;
  return !index_.segmentBlocked(a, b, s);
}

bool VisibilityPlanner::pointFree(const Vec2& p) const { return index_.depth(p) <= options_.contact_tolerance_m; }

std::size_t VisibilityPlanner::vertexCount() const {
  return static_cast<std::size_t>(std::count(alive_.begin(), alive_.end(), true));
}

std::size_t VisibilityPlanner::edgeCount() const {
  std::size_t e = 0;
  for (const auto& l : adj_) e += l.size();
  return e / 2;
}

std::vector<std::pair<Vec2, Vec2>> VisibilityPlanner::edges() const {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> ids;
  for (std::size_t i = 0; i < adj_.size(); ++i)
    for (const Edge& e : adj_[i])
      if (e.to > i) ids.emplace_back(static_cast<std::uint32_t>(i), e.to);
  std::sort(ids.begin(), ids.end());
  std::vector<std::pair<Vec2, Vec2>> out;
  for (const auto& [i, j] : ids) out.emplace_back(obstacles_.vertices[i].p, obstacles_.vertices[j].p);
  return out;
}

PlanResult VisibilityPlanner::plan(const Vec2& start, const Vec2& goal) const {
  if (!start.allFinite() || !goal.allFinite()) throw InvalidArgument("plan: start and goal must be finite");
  PlanResult result;
  const std::size_t n = obstacles_.vertices.size();
  const std::uint32_t S = static_cast<std::uint32_t>(n), G = static_cast<std::uint32_t>(n + 1);
  const auto pos = [&](std::uint32_t v) -> const Vec2& {
    return v == S ? start : v == G ? goal : obstacles_.vertices[v].p;
  };
  PieceIndex::Scratch scratch;
  const auto free = [&](const Vec2& a, const Vec2& b) {
    ++result.segment_tests;
    return !index_.segmentBlocked(a, b, scratch);
  };
  struct Entry {
    double f, g;
    std::uint32_t v, parent;
    bool verified;
  };
  // Ties on f go to the larger g (deeper first), then to the lower vertex id: deterministic.
  const auto worse = [](const Entry& a, const Entry& b) {
    if (a.f != b.f) return a.f > b.f;
    if (a.g != b.g) return a.g < b.g;
    return a.v > b.v;
  };
  std::priority_queue<Entry, std::vector<Entry>, decltype(worse)> open(worse);
  std::vector<double> best(n + 2, std::numeric_limits<double>::infinity());
  std::vector<std::uint32_t> parent(n + 2, std::numeric_limits<std::uint32_t>::max());
  std::vector<bool> closed(n + 2, false);
  const auto h = [&](const Vec2& p) { return (goal - p).norm(); };
  // Lazy edges from the start: the straight line is the shortest way to a vertex, so once it is
  // verified at its pop nothing can improve on it.
  {
    const double d = (goal - start).norm();
    open.push({d, d, G, S, false});
  }
  for (std::uint32_t v = 0; v < n; ++v) {
    if (!alive_[v]) continue;
    const Vec2 d = obstacles_.vertices[v].p - start;
    if (!tangentAt(v, -d)) continue;
    const double g = d.norm();
    open.push({g + h(obstacles_.vertices[v].p), g, v, S, false});
  }
  best[S] = 0;
  closed[S] = true;
  while (!open.empty()) {
    const Entry e = open.top();
    open.pop();
    if (closed[e.v]) continue;
    if (!e.verified && !free(pos(e.parent), pos(e.v))) continue;
    closed[e.v] = true;
    best[e.v] = e.g;
    parent[e.v] = e.parent;
    if (e.v == G) break;
    ++result.expanded;
    const Vec2& p = pos(e.v);
    for (const Edge& ed : adj_[e.v]) {
      if (closed[ed.to]) continue;
      const double g = e.g + ed.length;
      if (g >= best[ed.to]) continue;
      best[ed.to] = g;
      open.push({g + h(obstacles_.vertices[ed.to].p), g, ed.to, e.v, true});
    }
    if (tangentAt(e.v, goal - p)) {
      const double g = e.g + (goal - p).norm();
      open.push({g, g, G, e.v, false});
    }
  }
  if (!closed[G]) return result;
  result.found = true;
  for (std::uint32_t v = G; v != S; v = parent[v]) result.path.push_back(pos(v));
  result.path.push_back(start);
  std::reverse(result.path.begin(), result.path.end());
  result.length_m = best[G];
  return result;
}

}  // namespace selfloc::planning
