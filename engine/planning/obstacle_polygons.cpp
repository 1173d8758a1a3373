#include "engine/planning/obstacle_polygons.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "engine/error.h"

namespace selfloc::planning {
namespace {

std::size_t idx(long x, long y, long w) {
  return static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
}

// 1-D running max (dilate) or min (erode) over a window of 2k+1 along rows or columns; cells beyond
// the mask take `outside`.
void filter1d(std::vector<std::uint8_t>& m, long w, long h, long k, bool along_x, bool dilate, std::uint8_t outside) {
  std::vector<std::uint8_t> out(m.size());
  const long n = along_x ? w : h, lines = along_x ? h : w;
  std::vector<int> prefix(static_cast<std::size_t>(n) + 1);
  for (long l = 0; l < lines; ++l) {
    prefix[0] = 0;
    for (long i = 0; i < n; ++i) {
      const std::uint8_t v = along_x ? m[idx(i, l, w)] : m[idx(l, i, w)];
      prefix[static_cast<std::size_t>(i) + 1] = prefix[static_cast<std::size_t>(i)] + v;
    }
    for (long i = 0; i < n; ++i) {
      const long lo = i - k, hi = i + k;
      const bool beyond = lo < 0 || hi >= n;
      const int ones = prefix[static_cast<std::size_t>(std::min(hi, n - 1)) + 1] - prefix[static_cast<std::size_t>(std::max(lo, 0L))];
      const long inside = std::min(hi, n - 1) - std::max(lo, 0L) + 1;
      std::uint8_t v;
      if (dilate)
        v = (ones > 0 || (beyond && outside)) ? 1 : 0;
      else
        v = (ones == inside && (!beyond || outside)) ? 1 : 0;
      (along_x ? out[idx(i, l, w)] : out[idx(l, i, w)]) = v;
    }
  }
  m.swap(out);
}

// Labels the connected components of cells equal to `value` (8- or 4-connected); calls
// f(cells, touches_border) for each.
template <class F>
void components(const std::vector<std::uint8_t>& m, long w, long h, std::uint8_t value, bool eight, F&& f) {
  std::vector<std::uint8_t> seen(m.size(), 0);
  std::vector<std::size_t> stack, comp;
  for (long y0 = 0; y0 < h; ++y0)
    for (long x0 = 0; x0 < w; ++x0) {
      const std::size_t s = idx(x0, y0, w);
      if (m[s] != value || seen[s]) continue;
      seen[s] = 1;
      stack.assign(1, s);
      comp.clear();
      bool border = false;
      while (!stack.empty()) {
        const std::size_t c = stack.back();
        stack.pop_back();
        comp.push_back(c);
        const long x = static_cast<long>(c % static_cast<std::size_t>(w)), y = static_cast<long>(c / static_cast<std::size_t>(w));
        if (x == 0 || y == 0 || x == w - 1 || y == h - 1) border = true;
        for (long dy = -1; dy <= 1; ++dy)
          for (long dx = -1; dx <= 1; ++dx) {
            if ((dx == 0 && dy == 0) || (!eight && dx != 0 && dy != 0)) continue;
            const long nx = x + dx, ny = y + dy;
            if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
            const std::size_t n = idx(nx, ny, w);
            if (m[n] == value && !seen[n]) {
              seen[n] = 1;
              stack.push_back(n);
            }
          }
      }
      f(comp, border);
    }
}

double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

}  // namespace

double signedArea2(const Ring& ring) {
  double a = 0;
  const std::size_t n = ring.points.size();
  for (std::size_t i = 0; i < n; ++i) a += cross(ring.points[i], ring.points[(i + 1) % n]);
  return a;
}

ObstacleMask obstacleMask(const OccupancyGrid& grid, const ObstacleOptions& options, ObstacleStats* stats) {
  options.validate();
  grid.validate();
  ObstacleStats local;
  ObstacleStats& st = stats ? *stats : local;
  ObstacleMask m;
  m.resolution = grid.resolution;
  m.pad = options.closing_cells + 2;
  m.width = grid.width + 2 * m.pad;
  m.height = grid.height + 2 * m.pad;
  m.origin = grid.origin - Vec2::Constant(static_cast<double>(m.pad) * grid.resolution);
  const std::uint8_t outside = options.unknown_is_obstacle ? 1 : 0;
  m.cells.assign(static_cast<std::size_t>(m.width) * static_cast<std::size_t>(m.height), outside);
  for (long y = 0; y < grid.height; ++y)
    for (long x = 0; x < grid.width; ++x) {
      const CellState s = grid.at(x, y);
      const bool obstacle = s == CellState::Obstacle || (s == CellState::Unknown && options.unknown_is_obstacle);
      m.cells[idx(x + m.pad, y + m.pad, m.width)] = obstacle ? 1 : 0;
      st.obstacle_cells_in += obstacle ? 1 : 0;
    }
  const auto ones = [&] { return static_cast<std::size_t>(std::count(m.cells.begin(), m.cells.end(), 1)); };
  if (options.closing_cells > 0) {
    const std::size_t before = ones();
    const long k = options.closing_cells;
    filter1d(m.cells, m.width, m.height, k, true, true, outside);
    filter1d(m.cells, m.width, m.height, k, false, true, outside);
    filter1d(m.cells, m.width, m.height, k, true, false, outside);
    filter1d(m.cells, m.width, m.height, k, false, false, outside);
    st.closed_cells = ones() - before;
  }
  const double cell_area = grid.resolution * grid.resolution;
  // Specks: small obstacle components that do not reach the margin (the margin is the map's edge).
  components(m.cells, m.width, m.height, 1, true, [&](const std::vector<std::size_t>& comp, bool border) {
    if (border || static_cast<double>(comp.size()) * cell_area >= options.min_obstacle_area_m2) return;
    for (std::size_t c : comp) m.cells[c] = 0;
    ++st.specks_dropped;
    st.speck_cells_dropped += comp.size();
  });
  // Enclosed free pockets.
  components(m.cells, m.width, m.height, 0, false, [&](const std::vector<std::size_t>& comp, bool border) {
    if (border || static_cast<double>(comp.size()) * cell_area >= options.min_hole_area_m2) return;
    for (std::size_t c : comp) m.cells[c] = 1;
    ++st.holes_filled;
  });
  return m;
}

Ring smoothRing(const Ring& ring, double tolerance) {
  const std::size_t n = ring.points.size();
  if (n < 4 || tolerance <= 0) return ring;
  const auto& p = ring.points;
  const auto turn = [&](std::size_t i) {
    return cross(p[i] - p[(i + n - 1) % n], p[(i + 1) % n] - p[i]);
  };
  // Start at a convex corner (a left turn): it is kept, so the ring closes on a kept vertex.
  std::size_t start = n;
  for (std::size_t i = 0; i < n && start == n; ++i)
    if (turn(i) > 0) start = i;
  if (start == n) return ring;
  // A chord i -> j may replace the vertices between when each lies on its obstacle side (left) or on
  // it, within `tolerance`. The search stops at the first vertex farther than that from a chord.
  const double eps = 1e-9 * (1.0 + tolerance);
  // A chord spans at most this many vertices (a staircase 1.6 m long at 5 cm cells): along a long
  // digital line no vertex is ever deep, and the search would otherwise run to the ring's end.
  constexpr std::size_t kMaxChordVertices = 64;
  Ring out;
  std::size_t i = 0;  // offsets from start
  while (i < n) {
    const Vec2& a = p[(start + i) % n];
    out.points.push_back(a);
    std::size_t best = i + 1;
    for (std::size_t j = i + 2; j <= n && j <= i + kMaxChordVertices; ++j) {
      const Vec2& b = p[(start + j) % n];
      const Vec2 d = b - a;
      const double len = d.norm();
      if (len <= 0) break;
      bool ok = true, deep = false;
      for (std::size_t k = i + 1; k < j; ++k) {
        const double c = cross(d, p[(start + k) % n] - a) / len;  // > 0: obstacle side
        if (c < -eps) ok = false;
        if (std::abs(c) > tolerance) deep = true;
      }
      if (deep) break;
      if (ok) best = j;
    }
    i = best;
  }
  if (out.points.size() < 3 || std::abs(signedArea2(out)) <= 1e-12) return ring;
  return out;
}

std::vector<Ring> obstacleRings(const ObstacleMask& m, const ObstacleOptions& options, ObstacleStats* stats) {
  options.validate();
  ObstacleStats local;
  ObstacleStats& st = stats ? *stats : local;
  // Directed cell sides with the obstacle on the left, indexed by their start corner; corner (i, j) of
  // the lattice is the lower-left corner of cell (i, j). Directions: 0 +x, 1 +y, 2 -x, 3 -y.
  const long W = m.width + 1, H = m.height + 1;
  std::vector<std::uint8_t> out(static_cast<std::size_t>(W) * static_cast<std::size_t>(H), 0);
  constexpr std::array<long, 4> DX{1, 0, -1, 0}, DY{0, 1, 0, -1};
  for (long y = 0; y < m.height; ++y)
    for (long x = 0; x < m.width; ++x) {
      if (!m.at(x, y)) continue;
      if (!m.at(x, y - 1)) out[idx(x, y, W)] |= 1u << 0;          // bottom: (x,y) -> (x+1,y)
      if (!m.at(x + 1, y)) out[idx(x + 1, y, W)] |= 1u << 1;      // right: (x+1,y) -> (x+1,y+1)
      if (!m.at(x, y + 1)) out[idx(x + 1, y + 1, W)] |= 1u << 2;  // top: (x+1,y+1) -> (x,y+1)
      if (!m.at(x - 1, y)) out[idx(x, y + 1, W)] |= 1u << 3;      // left: (x,y+1) -> (x,y)
    }
  std::vector<Ring> rings;
  const double tol = options.smoothing_m;
  for (long y0 = 0; y0 < H; ++y0)
    for (long x0 = 0; x0 < W; ++x0) {
      while (out[idx(x0, y0, W)] != 0) {
        int d = 0;
        while (!(out[idx(x0, y0, W)] & (1u << d))) ++d;
        std::vector<std::array<long, 2>> corners;
        long x = x0, y = y0;
        int prev = -1;
        for (;;) {
          std::uint8_t& o = out[idx(x, y, W)];
          if (prev >= 0) {
            // At a corner two obstacle cells share diagonally, turn right: the cells are one obstacle.
            const int right = (prev + 3) % 4, straight = prev, left = (prev + 1) % 4;
            if (o & (1u << right)) d = right;
            else if (o & (1u << straight)) d = straight;
            else if (o & (1u << left)) d = left;
            else break;  // back at the start
          }
          if (!(o & (1u << d))) break;
          o = static_cast<std::uint8_t>(o & ~(1u << d));
          if (d != prev) corners.push_back({x, y});
          x += DX[static_cast<std::size_t>(d)];
          y += DY[static_cast<std::size_t>(d)];
          prev = d;
        }
        // The first corner is a turn only if the last direction differs from the first.
        Ring r;
        for (const auto& c : corners)
          r.points.push_back(m.origin + m.resolution * Vec2(static_cast<double>(c[0]), static_cast<double>(c[1])));
        if (r.points.size() < 3) continue;
        // Drop vertices that are not turns (the start, when the ring enters it straight).
        Ring clean;
        const std::size_t n = r.points.size();
        for (std::size_t i = 0; i < n; ++i) {
          const Vec2& a = r.points[(i + n - 1) % n];
          const Vec2& b = r.points[i];
          const Vec2& c = r.points[(i + 1) % n];
          if (std::abs(cross(b - a, c - b)) > 1e-12 * m.resolution * m.resolution || (c - b).dot(b - a) < 0)
            clean.points.push_back(b);
        }
        if (clean.points.size() < 3) continue;
        st.vertices_traced += clean.points.size();
        Ring s = smoothRing(clean, tol);
        st.vertices += s.points.size();
        rings.push_back(std::move(s));
      }
    }
  st.rings = rings.size();
  return rings;
}

std::vector<Ring> obstacleRings(const OccupancyGrid& grid, const ObstacleOptions& options, ObstacleStats* stats) {
  return obstacleRings(obstacleMask(grid, options, stats), options, stats);
}

}  // namespace selfloc::planning
