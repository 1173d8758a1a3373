// The visibility-graph planner against paths known exactly, a brute-force grid Dijkstra, an
// independent collision check on the raw cells, and itself built from scratch and incrementally.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <queue>
#include <random>

#include "engine/error.h"
#include "engine/planning/grid_planner.h"
#include "engine/planning/planning_map.h"
#include "engine/planning/visibility_planner.h"
#include "planning_test_maps.h"

namespace selfloc::planning {
namespace {
using test::fillRect;
using test::freeGrid;

// Shortest path from s to g around one disc (centre c, radius r), wrapping on the side of the smaller
// angle between s - c and g - c (or the larger): two tangents and an arc.
double aroundCorner(const Vec2& s, const Vec2& g, const Vec2& c, double r, bool larger_side = false) {
  const double d1 = (s - c).norm(), d2 = (g - c).norm();
  double theta = std::acos(std::clamp((s - c).dot(g - c) / (d1 * d2), -1.0, 1.0));
  if (larger_side) theta = 2 * std::numbers::pi - theta;
  const double wrap = theta - std::acos(r / d1) - std::acos(r / d2);
  EXPECT_GT(wrap, 0) << "the straight line would not touch the disc";
  return std::sqrt(d1 * d1 - r * r) + std::sqrt(d2 * d2 - r * r) + r * wrap;
}

struct Planned {
  PlanningMap map;
  std::unique_ptr<VisibilityPlanner> planner;
};

Planned prepare(const OccupancyGrid& g, double width, double arc_step = GrowOptions{}.max_arc_step_rad,
                ObstacleOptions oo = {}) {
  GrowOptions go;
  go.robot_width_m = width;
  go.max_arc_step_rad = arc_step;
  Planned p{buildPlanningMap(g, oo, go), nullptr};
  p.planner = std::make_unique<VisibilityPlanner>(p.map.grown);
  return p;
}

TEST(PlanningVisibility, ConvexBlockExactPath) {
  OccupancyGrid g = freeGrid(0, 0, 6, 6, 0.05);
  fillRect(g, 2, 2, 4, 3);  // cells with centres in the block: the block is [2, 4] x [2, 3] minus half cells
  // The cell centres 2.025 .. 3.975 fill [2.0, 4.0] x [2.0, 3.0] exactly.
  const double r = 0.25;
  const Vec2 s(1, 2.5), goal(5, 4.5);
  for (double step : {GrowOptions{}.max_arc_step_rad, degToRad(1.0)}) {
    auto p = prepare(g, 2 * r, step);
    const PlanResult res = p.planner->plan(s, goal);
    ASSERT_TRUE(res.found);
    const double exact = aroundCorner(s, goal, Vec2(2, 3), r);
    // The grown corner is a polygon circumscribed to the arc: never shorter than the exact path, and
    // longer by at most the polygon's excess over the arc (tan(h) / h - 1 of the arc, h half a step).
    // longer than the path around the disc through the polygon's vertices (radius r / cos(step / 2)),
    // which avoids the polygon too.
    EXPECT_GE(res.length_m, exact - 1e-9);
    EXPECT_LE(res.length_m, aroundCorner(s, goal, Vec2(2, 3), r / std::cos(step / 2)) + 1e-9) << "step " << step;
    EXPECT_NEAR(res.path.front().x(), s.x(), 1e-12);
    EXPECT_NEAR(res.path.back().y(), goal.y(), 1e-12);
    EXPECT_GE(test::pathClearance(res.path, g), r - 1e-9);
  }
}

TEST(PlanningVisibility, CorridorWithBendExactPath) {
  // An L-shaped corridor: y in [0, 1] for x in [0, 4], and x in [3, 4] for y in [0, 4].
  OccupancyGrid g = freeGrid(-0.5, -0.5, 4.5, 4.5, 0.05);
  for (long y = 0; y < g.height; ++y)
    for (long x = 0; x < g.width; ++x) {
      const Vec2 c = g.cellCenter(x, y);
      const bool arm1 = c.x() > 0 && c.x() < 4 && c.y() > 0 && c.y() < 1;
      const bool arm2 = c.x() > 3 && c.x() < 4 && c.y() > 0 && c.y() < 4;
      g.cells[static_cast<std::size_t>(y * g.width + x)] = (arm1 || arm2) ? CellState::Free : CellState::Obstacle;
    }
  const double r = 0.2;
  const Vec2 s(0.5, 0.5), goal(3.5, 3.5);
  auto p = prepare(g, 2 * r, degToRad(1.0));
  const PlanResult res = p.planner->plan(s, goal);
  ASSERT_TRUE(res.found);
  // Around the inner corner (3, 1) on its lower right: the larger angle between the two directions.
  const double exact = aroundCorner(s, goal, Vec2(3, 1), r, true);
  EXPECT_GE(res.length_m, exact - 1e-9);
  EXPECT_LE(res.length_m, aroundCorner(s, goal, Vec2(3, 1), r / std::cos(degToRad(0.5)), true) + 1e-9);
  EXPECT_GE(test::pathClearance(res.path, g), r - 1e-9);
}

// A brute-force reference: Dijkstra over the cell centres with moves to every cell within 3 cells
// whose straight segment keeps r from every obstacle cell (exact segment-square distances): no
// polygons, no growing, no visibility graph. Its paths are within a few per cent (the directions of
// the moves are 18.4 degrees apart at most: 1 / cos(9.2 deg) = 1.013) and the snapping of start and
// goal to cell centres of the shortest path in the exactly grown map.
double referenceLength(const OccupancyGrid& g, double r, const Vec2& s, const Vec2& goal, bool& found) {
  std::vector<Vec2> obst;
  for (long y = 0; y < g.height; ++y)
    for (long x = 0; x < g.width; ++x)
      if (g.at(x, y) != CellState::Free) obst.push_back(g.origin + g.resolution * Vec2(static_cast<double>(x), static_cast<double>(y)));
  const double res = g.resolution;
  const auto clearSeg = [&](const Vec2& a, const Vec2& b) {
    const Vec2 lo = a.cwiseMin(b) - Vec2::Constant(r + res), hi = a.cwiseMax(b) + Vec2::Constant(r);
    for (const Vec2& o : obst) {
      if (o.x() < lo.x() || o.y() < lo.y() || o.x() > hi.x() || o.y() > hi.y()) continue;
      if (test::segmentBoxDistance(a, b, o, o + Vec2::Constant(res)) < r) return false;
    }
    return true;
  };
  const long W = g.width, H = g.height;
  std::vector<double> clearance(static_cast<std::size_t>(W * H), 0);
  for (long y = 0; y < H; ++y)
    for (long x = 0; x < W; ++x) {
      const Vec2 c = g.cellCenter(x, y);
      double best = 1e300;
      for (const Vec2& o : obst) best = std::min(best, test::pointBoxDistance(c, o, o + Vec2::Constant(res)));
      clearance[static_cast<std::size_t>(y * W + x)] = best;
    }
  const auto nearestFree = [&](const Vec2& p) {
    long bx = -1, by = -1;
    double bd = 1e300;
    for (long y = 0; y < H; ++y)
      for (long x = 0; x < W; ++x) {
        const double d = (g.cellCenter(x, y) - p).norm();
        if (clearance[static_cast<std::size_t>(y * W + x)] >= r && d < bd && clearSeg(p, g.cellCenter(x, y))) {
          bd = d;
          bx = x;
          by = y;
        }
      }
    return std::tuple<long, long, double>{bx, by, bd};
  };
  const auto [sx, sy, sd] = nearestFree(s);
  const auto [gx, gy, gd] = nearestFree(goal);
  found = false;
  if (sx < 0 || gx < 0) return 0;
  std::vector<double> dist(static_cast<std::size_t>(W * H), std::numeric_limits<double>::infinity());
  using Item = std::pair<double, long>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
  dist[static_cast<std::size_t>(sy * W + sx)] = 0;
  q.push({0, sy * W + sx});
  while (!q.empty()) {
    const auto [d, c] = q.top();
    q.pop();
    if (d > dist[static_cast<std::size_t>(c)]) continue;
    if (c == gy * W + gx) {
      found = true;
      return d + sd + gd;
    }
    const long x = c % W, y = c / W;
    const Vec2 pc = g.cellCenter(x, y);
    for (long dy = -3; dy <= 3; ++dy)
      for (long dx = -3; dx <= 3; ++dx) {
        if ((dx == 0 && dy == 0) || std::gcd(std::abs(dx), std::abs(dy)) != 1) continue;
        const long nx = x + dx, ny = y + dy;
        if (nx < 0 || ny < 0 || nx >= W || ny >= H) continue;
        const std::size_t n = static_cast<std::size_t>(ny * W + nx);
        if (clearance[n] < r) continue;
        const double len = res * std::hypot(static_cast<double>(dx), static_cast<double>(dy));
        if (d + len >= dist[n]) continue;
        // Both ends clear by r + len / 2: every point of the move is (no test needed).
        const double cl = std::min(clearance[n], clearance[static_cast<std::size_t>(c)]);
        if (cl < r + len / 2 && !clearSeg(pc, g.cellCenter(nx, ny))) continue;
        dist[n] = d + len;
        q.push({d + len, static_cast<long>(n)});
      }
  }
  return 0;
}

TEST(PlanningVisibility, MatchesBruteForceGridDijkstra) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(0, 1);
  int compared = 0;
  for (int map = 0; map < 4; ++map) {
    OccupancyGrid g = freeGrid(0, 0, 3, 2.5, 0.05);
    test::border(g, 0.1);
    for (int k = 0; k < 6; ++k) {
      const double x = 0.3 + 2.2 * U(rng), y = 0.3 + 1.7 * U(rng);
      fillRect(g, x, y, x + 0.1 + 0.5 * U(rng), y + 0.1 + 0.4 * U(rng));
    }
    const double r = 0.12;
    auto p = prepare(g, 2 * r);
    for (int q = 0; q < 5; ++q) {
      Vec2 s, t;
      do s = Vec2(0.2 + 2.6 * U(rng), 0.2 + 2.1 * U(rng));
      while (!p.planner->pointFree(s) || test::pathClearance({s, s}, g) < r + 0.05);
      do t = Vec2(0.2 + 2.6 * U(rng), 0.2 + 2.1 * U(rng));
      while (!p.planner->pointFree(t) || test::pathClearance({t, t}, g) < r + 0.05);
      bool ref_found = false;
      const double ref = referenceLength(g, r, s, t, ref_found);
      const PlanResult res = p.planner->plan(s, t);
      ASSERT_EQ(res.found, ref_found) << "map " << map << " query " << q;
      if (!res.found) continue;
      ++compared;
      EXPECT_GE(test::pathClearance(res.path, g), r - 1e-9);
      // The reference snaps both ends to cell centres (up to half a cell diagonal each) and bends in
      // steps of its move directions (+1.3%); the planner's corners lie up to 2% of r out.
      EXPECT_LE(res.length_m, ref + 2 * 0.05 + 1e-9) << "map " << map << " query " << q;
      EXPECT_GE(res.length_m, ref / 1.0135 - 2 * 0.05) << "map " << map << " query " << q;
    }
  }
  EXPECT_GE(compared, 12);
}

TEST(PlanningVisibility, PathsNeverCrossGrownObstacles) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(0, 1);
  OccupancyGrid g = freeGrid(0, 0, 8, 6, 0.05);
  test::border(g, 0.1);
  for (int k = 0; k < 25; ++k) {
    const double x = 0.5 + 7 * U(rng), y = 0.5 + 5 * U(rng), a = U(rng) * std::numbers::pi;
    // Slanted bars: staircases that the smoothing straightens.
    for (double t = 0; t < 0.8; t += 0.01) fillRect(g, x + t * std::cos(a), y + t * std::sin(a), x + t * std::cos(a) + 0.06, y + t * std::sin(a) + 0.06);
  }
  const double r = 0.17;
  auto p = prepare(g, 2 * r);
  int found = 0;
  for (int q = 0; q < 40; ++q) {
    Vec2 s, t;
    do s = Vec2(8 * U(rng), 6 * U(rng));
    while (!p.planner->pointFree(s) || test::pathClearance({s, s}, g) < r);
    do t = Vec2(8 * U(rng), 6 * U(rng));
    while (!p.planner->pointFree(t) || test::pathClearance({t, t}, g) < r);
    const PlanResult res = p.planner->plan(s, t);
    if (!res.found) continue;
    ++found;
    // Against the grown pieces ...
    for (std::size_t i = 1; i < res.path.size(); ++i)
      for (const ConvexPiece& c : p.map.grown.pieces)
        ASSERT_FALSE(segmentEntersPiece(c, res.path[i - 1], res.path[i], 1e-6)) << "query " << q;
    // ... and against the raw cells inflated by the radius.
    EXPECT_GE(test::pathClearance(res.path, g), r - 1e-9) << "query " << q;
    // The grid baseline's path is collision-free too, and never shorter.
    GridPlanner grid(p.map.grown, g.origin, g.resolution, g.width, g.height);
    const PlanResult gr = grid.plan(s, t);
    if (gr.found) {
      EXPECT_GE(gr.length_m, res.length_m - 1e-9);
      EXPECT_GE(test::pathClearance(gr.path, g), r - 1e-9);
    }
  }
  EXPECT_GE(found, 20);
}

TEST(PlanningVisibility, PassageTwoCentimetresWiderIsUsedNarrowerIsNot) {
  // A wall 0.2 m thick across the room with a gap of 12 cells (0.6 m).
  OccupancyGrid g = freeGrid(0, 0, 5, 4, 0.05);
  test::border(g, 0.1);
  fillRect(g, 2.4, 0, 2.6, 1.7);
  fillRect(g, 2.4, 2.3, 2.6, 4);
  const Vec2 s(1, 2), t(4, 2);
  const double gap = 0.6;
  {
    auto p = prepare(g, gap - 0.02);
    const PlanResult res = p.planner->plan(s, t);
    ASSERT_TRUE(res.found);
    EXPECT_NEAR(res.length_m, 3.0, 1e-9);  // straight through the gap
    EXPECT_GE(test::pathClearance(res.path, g), (gap - 0.02) / 2 - 1e-9);
  }
  {
    auto p = prepare(g, gap + 0.02);
    EXPECT_FALSE(p.planner->plan(s, t).found);
  }
}

TEST(PlanningVisibility, NarrowCurvedCorridorStaysPassable) {
  // A quarter ring corridor of centre (0, 0), radii 2.0 .. 2.6 m, cells of 5 cm: both walls are
  // staircases; a robot 8 cm narrower than the corridor gets through (the smoothing fills notches
  // only, so it narrows a corridor by up to smoothing_m at the concave wall, never widens one).
  OccupancyGrid g = freeGrid(-0.5, -0.5, 3.5, 3.5, 0.05);
  for (long y = 0; y < g.height; ++y)
    for (long x = 0; x < g.width; ++x) {
      const Vec2 c = g.cellCenter(x, y);
      const double rr = c.norm();
      const bool free = rr > 2.0 && rr < 2.6 && c.x() > -0.4 && c.y() > -0.4;
      g.cells[static_cast<std::size_t>(y * g.width + x)] = free ? CellState::Free : CellState::Obstacle;
    }
  const Vec2 s(2.3, 0.05), t(0.05, 2.3);
  auto p = prepare(g, 0.52);
  const PlanResult res = p.planner->plan(s, t);
  ASSERT_TRUE(res.found);
  EXPECT_GE(test::pathClearance(res.path, g), 0.26 - 1e-9);
  EXPECT_LT(p.map.stats.vertices, p.map.stats.vertices_traced);
  ObstacleOptions raw;
  raw.smoothing_m = 0;
  auto q = prepare(g, 0.52, GrowOptions{}.max_arc_step_rad, raw);
  EXPECT_LT(p.planner->vertexCount() * 4, q.planner->vertexCount() * 3) << "the staircases were not smoothed";
}

TEST(PlanningVisibility, UnreachableGoalIsNotFound) {
  OccupancyGrid g = freeGrid(0, 0, 4, 4, 0.05);
  test::border(g, 0.1);
  fillRect(g, 2.5, 2.5, 3.5, 2.6);  // a closed box around the goal
  fillRect(g, 2.5, 3.4, 3.5, 3.5);
  fillRect(g, 2.5, 2.5, 2.6, 3.5);
  fillRect(g, 3.4, 2.5, 3.5, 3.5);
  ObstacleOptions oo;
  oo.min_hole_area_m2 = 0;  // keep the pocket free, so the goal itself is valid
  auto p = prepare(g, 0.3, GrowOptions{}.max_arc_step_rad, oo);
  ASSERT_TRUE(p.planner->pointFree(Vec2(3, 3)));
  const PlanResult res = p.planner->plan(Vec2(1, 1), Vec2(3, 3));
  EXPECT_FALSE(res.found);
  EXPECT_TRUE(res.path.empty());
}

GrownObstacles boxObstacle(const Vec2& c, double hw, double hh, double width) {
  Ring ring{{c + Vec2(-hw, -hh), c + Vec2(hw, -hh), c + Vec2(hw, hh), c + Vec2(-hw, hh)}};
  GrowOptions go;
  go.robot_width_m = width;
  return growObstacles({ring}, go);
}

TEST(PlanningVisibility, IncrementalEqualsFromScratch) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(0, 1);
  OccupancyGrid g = freeGrid(0, 0, 10, 8, 0.05);
  test::border(g, 0.1);
  for (int k = 0; k < 12; ++k) {
    const double x = 0.5 + 8.5 * U(rng), y = 0.5 + 6.5 * U(rng);
    fillRect(g, x, y, x + 0.2 + 0.8 * U(rng), y + 0.2 + 0.6 * U(rng));
  }
  const double w = 0.4;
  auto p = prepare(g, w);
  VisibilityPlanner incremental(p.map.grown);
  GrownObstacles all = p.map.grown;
  for (int added = 0; added < 3; ++added) {
    const GrownObstacles box = boxObstacle(Vec2(1 + 8 * U(rng), 1 + 6 * U(rng)), 0.1 + 0.3 * U(rng), 0.1 + 0.3 * U(rng), w);
    incremental.addObstacles(box);
    append(all, box);
    const VisibilityPlanner scratch(all);
    ASSERT_EQ(incremental.vertexCount(), scratch.vertexCount());
    ASSERT_EQ(incremental.edges(), scratch.edges());
    for (int q = 0; q < 10; ++q) {
      Vec2 s, t;
      do s = Vec2(10 * U(rng), 8 * U(rng));
      while (!scratch.pointFree(s));
      do t = Vec2(10 * U(rng), 8 * U(rng));
      while (!scratch.pointFree(t));
      const PlanResult a = incremental.plan(s, t), b = scratch.plan(s, t);
      ASSERT_EQ(a.found, b.found);
      EXPECT_EQ(a.length_m, b.length_m);
      EXPECT_EQ(a.path, b.path);
    }
  }
}

TEST(PlanningVisibility, BuildIsTheSameAtEveryThreadCount) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0, 1);
  OccupancyGrid g = freeGrid(0, 0, 8, 8, 0.05);
  test::border(g, 0.1);
  for (int k = 0; k < 15; ++k) {
    const double x = 0.5 + 7 * U(rng), y = 0.5 + 7 * U(rng);
    fillRect(g, x, y, x + 0.1 + 0.6 * U(rng), y + 0.1 + 0.6 * U(rng));
  }
  const PlanningMap m = buildPlanningMap(g, {}, GrowOptions{});
  // Serial reference without the bucket index: every candidate pair, tangent at both ends, tested
  // against every piece.
  const auto& V = m.grown.vertices;
  std::vector<bool> alive(V.size());
  for (std::size_t v = 0; v < V.size(); ++v) {
    alive[v] = true;
    for (std::size_t k = 0; k < m.grown.pieces.size(); ++k)
      if (k != V[v].piece && m.grown.pieces[k].depth(V[v].p) > 1e-7) alive[v] = false;
  }
  const auto tangent = [&](const GrownVertex& v, const Vec2& d) {
    const Vec2 a = v.prev - v.p, b = v.next - v.p;
    const double s1 = (d.x() * a.y() - d.y() * a.x()) / (d.norm() * a.norm());
    const double s2 = (d.x() * b.y() - d.y() * b.x()) / (d.norm() * b.norm());
    return !((s1 > 1e-9 && s2 < -1e-9) || (s1 < -1e-9 && s2 > 1e-9));
  };
  std::vector<std::pair<Vec2, Vec2>> expected;
  for (std::size_t i = 0; i < V.size(); ++i)
    for (std::size_t j = i + 1; j < V.size(); ++j) {
      if (!alive[i] || !alive[j]) continue;
      const Vec2 d = V[j].p - V[i].p;
      if (d.norm() <= 1e-12 || !tangent(V[i], d) || !tangent(V[j], -d)) continue;
      bool blocked = false;
      for (const ConvexPiece& c : m.grown.pieces)
        if (segmentEntersPiece(c, V[i].p, V[j].p, 1e-7)) {
          blocked = true;
          break;
        }
      if (!blocked) expected.emplace_back(V[i].p, V[j].p);
    }
  ASSERT_GT(expected.size(), 100u);
  for (int threads : {1, 2, 3, 8}) {
    const VisibilityPlanner p(m.grown, {}, threads);
    EXPECT_EQ(p.edges(), expected) << threads << " threads";
  }
}

TEST(PlanningVisibility, BadOptionsAreClearErrors) {
  GrowOptions go;
  go.robot_width_m = -1;
  EXPECT_THROW(go.validate(), InvalidArgument);
  go.robot_width_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(growObstacles({}, go), InvalidArgument);
  VisibilityOptions vo;
  vo.bucket_m = 0;
  EXPECT_THROW(VisibilityPlanner(GrownObstacles{}, vo), InvalidArgument);
  const VisibilityPlanner empty{GrownObstacles{}};
  const PlanResult r = empty.plan(Vec2(0, 0), Vec2(3, 4));
  ASSERT_TRUE(r.found);
  EXPECT_DOUBLE_EQ(r.length_m, 5.0);
  EXPECT_THROW(empty.plan(Vec2(0, std::nan("")), Vec2(1, 1)), InvalidArgument);
}

TEST(PlanningEndpoints, OffTheMapInsideAnObstacleOrTooClose) {
  OccupancyGrid g = freeGrid(0, 0, 4, 4, 0.05);
  test::border(g, 0.1);
  fillRect(g, 1.5, 1.5, 2.5, 2.5);
  GrowOptions go;
  go.robot_width_m = 0.4;
  const PlanningMap m = buildPlanningMap(g, {}, go);
  const VisibilityPlanner p(m.grown);
  const auto check = [&](const Vec2& q) { checkEndpoint(m, q, "start", [&](const Vec2& x) { return p.pointFree(x); }); };
  const auto message = [&](const Vec2& q) {
    try {
      check(q);
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message(Vec2(-1, 2)).find("off the map"), std::string::npos);
  EXPECT_NE(message(Vec2(2, 9)).find("off the map"), std::string::npos);
  EXPECT_NE(message(Vec2(2, 2)).find("inside an obstacle"), std::string::npos);
  EXPECT_NE(message(Vec2(1.4, 2)).find("closer than half the robot's width"), std::string::npos);
  EXPECT_EQ(message(Vec2(0.6, 0.6)), "");
}

}  // namespace
}  // namespace selfloc::planning
