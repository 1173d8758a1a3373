#include "engine/grid/vote_grid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

#include "engine/error.h"
#include "grazing_corridor.h"

namespace selfloc {
namespace {

constexpr double kPi = std::numbers::pi;

using CellList = std::vector<std::pair<long, long>>;

// The observed cells of a grid in row-major order.
CellList observedCells(const VoteGrid& g) {
  CellList out;
  const CellIndex c0 = g.firstCell();
  for (long cy = c0.y; cy < c0.y + g.height(); ++cy)
    for (long cx = c0.x; cx < c0.x + g.width(); ++cx)
      if (g.observed(cx, cy)) out.emplace_back(cx, cy);
  return out;
}

// Does the segment a -> b touch the closed box [x0, x1] x [y0, y1] (grown by eps)? Liang-Barsky.
bool segmentTouchesBox(const Vec2& a, const Vec2& b, double x0, double y0, double x1, double y1, double eps) {
  double t0 = 0.0, t1 = 1.0;
  const Vec2 d = b - a;
  const double p[4] = {-d.x(), d.x(), -d.y(), d.y()};
  const double q[4] = {a.x() - (x0 - eps), (x1 + eps) - a.x(), a.y() - (y0 - eps), (y1 + eps) - a.y()};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0.0) {
      if (q[i] < 0.0) return false;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0.0)
      t0 = std::max(t0, t);
    else
      t1 = std::min(t1, t);
    if (t0 > t1) return false;
  }
  return true;
}

// A scan from `sensor` (181 rays over +-45 deg) that ends on the vertical wall x = wall_x in the world.
std::vector<float> rangesToWall(const Pose2& sensor, double angle_min, double inc, int n, double wall_x) {
  std::vector<float> r(n);
  for (int k = 0; k < n; ++k) {
    const double a = sensor.theta + angle_min + k * inc;
    r[k] = static_cast<float>((wall_x - sensor.x) / std::cos(a));
  }
  return r;
}

TEST(VoteGridTraversal, KnownRayVisitsExactlyItsCells) {
  VoteGridOptions o;
  o.resolution = 1.0;
  VoteGrid g(o);
  g.addRay({0.5, 0.5}, {3.5, 2.5}, true);
  // y = 0.5 + (2/3)(x - 0.5) crosses x = 1 at y = 0.83, y = 1 at x = 1.25, x = 2 at y = 1.5, y = 2 at
  // x = 2.75, x = 3 at y = 2.17.
  const CellList expected = {{0, 0}, {1, 0}, {1, 1}, {2, 1}, {2, 2}, {3, 2}};
  CellList got = observedCells(g);
  std::sort(got.begin(), got.end());
  CellList want = expected;
  std::sort(want.begin(), want.end());
  EXPECT_EQ(got, want);
  for (const auto& [cx, cy] : expected) {
    const bool end = cx == 3 && cy == 2;
    EXPECT_EQ(g.vote(cx, cy), end ? -3 : 1) << cx << "," << cy;
  }
  EXPECT_EQ(g.firstCell(), (CellIndex{0, 0}));
  EXPECT_EQ(g.width(), 4);
  EXPECT_EQ(g.height(), 3);
}

TEST(VoteGridTraversal, AxisAlignedAndSingleCellRays) {
  VoteGridOptions o;
  o.hit_margin = 0;  // the traversal itself (the margin has its own test)
  o.resolution = 0.1;
  VoteGrid g(o);
  g.addRay({0.05, 0.05}, {-0.25, 0.05}, true);  // leftwards along a row: cells 0, -1, -2 free, -3 hit
  EXPECT_EQ(observedCells(g), (CellList{{-3, 0}, {-2, 0}, {-1, 0}, {0, 0}}));
  EXPECT_EQ(g.vote(-3, 0), -3);
  EXPECT_EQ(g.vote(-1, 0), 1);
  // A ray that starts and ends in the same cell: only the occupied vote, or nothing without a hit.
  VoteGrid h(o);
  h.addRay({0.51, 0.51}, {0.58, 0.55}, false);
  EXPECT_TRUE(h.empty());
  h.addRay({0.51, 0.51}, {0.58, 0.55}, true);
  EXPECT_EQ(observedCells(h), (CellList{{5, 5}}));
  EXPECT_EQ(h.vote(5, 5), -3);
}

// Random rays, anywhere around the origin (negative coordinates included): the walk is a 4-connected
// path of |dx| + |dy| + 1 cells from the start cell to the end cell, every cell of it touches the
// segment, and every point sampled densely on the segment lies in one of its cells.
TEST(VoteGridTraversal, RandomRaysAreExactGridTraversals) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-3.0, 3.0);
  for (int trial = 0; trial < 300; ++trial) {
    VoteGridOptions o;
    o.hit_margin = 0;
    o.resolution = 0.05 + 0.1 * (trial % 3);
    VoteGrid g(o);
    const Vec2 a(U(rng), U(rng)), b(U(rng), U(rng));
    g.addRay(a, b, true);
    const CellIndex c0 = g.worldToCell(a), c1 = g.worldToCell(b);
    const CellList cells = observedCells(g);
    ASSERT_EQ(static_cast<long>(cells.size()), std::abs(c1.x - c0.x) + std::abs(c1.y - c0.y) + 1) << trial;
    EXPECT_EQ(g.vote(c1.x, c1.y), -3);
    long obstacles = 0;
    for (const auto& [cx, cy] : cells) {
      const Vec2 lo = g.cellCorner({cx, cy});
      EXPECT_TRUE(segmentTouchesBox(a, b, lo.x(), lo.y(), lo.x() + o.resolution, lo.y() + o.resolution, 1e-9))
          << "trial " << trial << " cell " << cx << "," << cy;
      obstacles += g.vote(cx, cy) < 0;
    }
    EXPECT_EQ(obstacles, 1);
    for (int s = 0; s <= 2000; ++s) {
      const CellIndex c = g.worldToCell(a + (b - a) * (s / 2000.0));
      ASSERT_TRUE(g.observed(c.x, c.y)) << "trial " << trial << " sample " << s;
    }
  }
}

TEST(VoteGrid, FreeAndOccupiedVotesAccumulateAndSaturate) {
  VoteGridOptions o;
  o.hit_margin = 0;
  o.min_vote = -10;
  o.max_vote = 5;
  VoteGrid g(o);
  const Vec2 a(0.025, 0.025), b(0.525, 0.025);  // cells 0..9 free, 10 hit
  g.addRay(a, b, true);
  EXPECT_EQ(g.vote(0, 0), 1);
  EXPECT_EQ(g.vote(10, 0), -3);
  EXPECT_EQ(g.state(10, 0), CellState::Unknown);  // seen once: not yet an obstacle
  EXPECT_EQ(g.state(5, 0), CellState::Unknown);   // seen free once: not yet free
  g.addRay(a, b, true);
  EXPECT_EQ(g.vote(5, 0), 2);
  EXPECT_EQ(g.state(5, 0), CellState::Free);
  EXPECT_EQ(g.vote(10, 0), -6);
  EXPECT_EQ(g.state(10, 0), CellState::Obstacle);
  for (int i = 0; i < 10; ++i) g.addRay(a, b, true);
  EXPECT_EQ(g.vote(5, 0), 5);     // max_vote
  EXPECT_EQ(g.vote(10, 0), -10);  // min_vote
  EXPECT_EQ(g.count(CellState::Free), 10u);
  EXPECT_EQ(g.count(CellState::Obstacle), 1u);
  EXPECT_EQ(g.count(CellState::Unknown), 0u);
  // Never observed: vote 0, Unknown, even where 0 would pass a threshold.
  EXPECT_EQ(g.vote(3, 7), 0);
  EXPECT_FALSE(g.observed(3, 7));
  VoteGridOptions lenient;
  lenient.free_threshold = 0;
  lenient.occupied_threshold = -1;
  VoteGrid h(lenient);
  h.addRay(a, b, true);
  EXPECT_EQ(h.state(0, 1), CellState::Unknown);
  EXPECT_EQ(h.state(0, 0), CellState::Free);
}

// A wall 2 m ahead: its cells are hit by ~3 rays per scan but voted once per scan, so one scan leaves
// them unknown and the second makes them obstacles; the space before it turns free.
// A hit casts no free vote within hit_margin of its end, so a ray that ends one cell behind the
// wall's surface (range noise) does not vote the surface cell free; a miss is free to its end.
TEST(VoteGrid, HitMarginSparesTheCellsBeforeAHit) {
  VoteGridOptions o;  // 5 cm cells
  o.hit_margin = 0.1;  // two cells (the default is one), so that the cell at the margin's edge shows
  VoteGrid g(o);
  const Vec2 a(0.025, 0.025), b(1.025, 0.025);  // cells 0..19 before the end, 20 hit
  g.addRay(a, b, true);
  EXPECT_EQ(g.vote(20, 0), -3);
  EXPECT_EQ(g.vote(17, 0), 1);        // 0.85 m from the origin: 0.15 m short of the end
  EXPECT_FALSE(g.observed(18, 0));    // 0.10 m short: inside the margin
  EXPECT_FALSE(g.observed(19, 0));
  VoteGrid miss(o);
  miss.addRay(a, b, false);
  EXPECT_EQ(miss.vote(19, 0), 1);
  EXPECT_FALSE(miss.observed(20, 0));
  // The same through addScan: one ray along +x of 1.0 m.
  VoteGrid s(o);
  s.addScan(Pose2(0.025, 0.025, 0), 0.0, 0.01, std::vector<float>{1.0f});
  EXPECT_EQ(s.vote(20, 0), -3);
  EXPECT_EQ(s.vote(17, 0), 1);
  EXPECT_FALSE(s.observed(19, 0));
  o.hit_margin = -0.1;
  EXPECT_THROW(o.validate(), InvalidArgument);
}

TEST(VoteGrid, WallBecomesAnObstacleAfterAFewScans) {
  const Pose2 sensor(0.0, 0.0, 0.0);
  const double amin = -kPi / 4, inc = degToRad(0.5);
  const std::vector<float> r = rangesToWall(sensor, amin, inc, 181, 2.025);
  VoteGrid g;
  g.addScan(sensor, amin, inc, r);
  const CellIndex wall = g.worldToCell({2.025, 0.01}), before = g.worldToCell({1.0, 0.01});
  EXPECT_EQ(wall, (CellIndex{40, 0}));
  EXPECT_EQ(g.vote(wall.x, wall.y), -3);  // one vote per scan, not one per ray
  EXPECT_EQ(g.state(wall), CellState::Unknown);
  EXPECT_EQ(g.vote(before.x, before.y), 1);
  EXPECT_EQ(g.vote(0, 0), 1);  // the sensor's own cell, passed by every ray: still one vote
  g.addScan(sensor, amin, inc, r);
  EXPECT_EQ(g.state(wall), CellState::Obstacle);
  EXPECT_EQ(g.state(before), CellState::Free);
  // The whole wall in view (y in [-2.025, 2.025]: rows -41 .. 40) is an obstacle, nothing else is.
  long wall_cells = 0;
  for (long cy = g.firstCell().y; cy < g.firstCell().y + g.height(); ++cy)
    wall_cells += g.state(40, cy) == CellState::Obstacle;
  EXPECT_EQ(wall_cells, 82);
  EXPECT_EQ(g.count(CellState::Obstacle), static_cast<std::size_t>(wall_cells));
  EXPECT_EQ(g.count(CellState::Free) + g.count(CellState::Obstacle) + g.count(CellState::Unknown),
            static_cast<std::size_t>(g.width() * g.height()));
}

// Within one scan a cell that some ray ends in counts as occupied even if another ray passes it.
TEST(VoteGrid, ScanVotesEachCellOnceWithHitsFirst) {
  VoteGrid g;
  g.addScan(Pose2(0.0, 0.0, 0.0), 0.0, 0.0, {1.025f, 2.025f});  // two rays along +x
  EXPECT_EQ(g.vote(20, 0), -3);  // hit by one ray, passed by the other
  EXPECT_EQ(g.vote(40, 0), -3);
  EXPECT_EQ(g.vote(10, 0), 1);   // passed by both: one free vote
  EXPECT_EQ(g.vote(30, 0), 1);
}

// Section 2.3: a temporary obstacle fades. A person stands 1 m ahead for two scans (an obstacle), then
// leaves; the scans that then see the wall at 3 m pass through the cell and make it free again.
TEST(VoteGrid, MovingObstaclesFade) {
  const Pose2 sensor(0.0, 0.0, 0.0);
  const std::vector<float> person = {1.025f, 1.025f, 1.025f}, wall = {3.025f, 3.025f, 3.025f};
  const double amin = -degToRad(0.5), inc = degToRad(0.5);
  VoteGrid g;
  const CellIndex c = g.worldToCell({1.025, 0.0});
  g.addScan(sensor, amin, inc, person);
  g.addScan(sensor, amin, inc, person);
  EXPECT_EQ(g.state(c), CellState::Obstacle);
  int passes = 0;
  while (g.state(c) != CellState::Free && passes < 100) {
    g.addScan(sensor, amin, inc, wall);
    ++passes;
    if (passes == 2) {
      EXPECT_EQ(g.state(c), CellState::Unknown);
    }
  }
  EXPECT_EQ(passes, 8);  // -6 -> +2
  EXPECT_EQ(g.state(g.worldToCell({3.025, 0.0})), CellState::Obstacle);

  // And a cell seen free many times stays free when a person crosses it once.
  VoteGrid h;
  for (int i = 0; i < 20; ++i) h.addScan(sensor, amin, inc, wall);
  h.addScan(sensor, amin, inc, person);
  EXPECT_EQ(h.state(c), CellState::Free);
  // A person crossing space never seen before, seen in one scan, is not an obstacle either.
  VoteGrid k;
  k.addScan(sensor, amin, inc, person);
  EXPECT_EQ(k.state(c), CellState::Unknown);
}

TEST(VoteGrid, GrowthKeepsVotesAtTheirWorldPositions) {
  VoteGrid g;
  const Pose2 sensor(0.3, -0.2, 0.4);
  const double amin = -kPi / 2, inc = degToRad(1.0);
  std::vector<float> r(181);
  for (int k = 0; k < 181; ++k) r[k] = static_cast<float>(1.0 + 0.5 * std::sin(0.1 * k));
  g.addScan(sensor, amin, inc, r);
  g.addScan(sensor, amin, inc, r);
  std::map<std::pair<long, long>, int> before;
  const CellIndex f0 = g.firstCell();
  for (long cy = f0.y; cy < f0.y + g.height(); ++cy)
    for (long cx = f0.x; cx < f0.x + g.width(); ++cx)
      if (g.observed(cx, cy)) before[{cx, cy}] = g.vote(cx, cy);
  ASSERT_GT(before.size(), 100u);
  std::vector<std::pair<Vec2, int>> by_world;
  for (const auto& [c, v] : before) by_world.emplace_back(g.cellCenter({c.first, c.second}), v);

  // Far away in every direction, well past any growth margin.
  g.addRay({-20.0, -15.0}, {-21.0, -16.0}, true);
  g.addRay({30.0, 25.0}, {31.0, 26.5}, true);
  g.addRay({-40.0, 40.0}, {-41.0, 41.0}, false);
  EXPECT_LT(g.firstCell().x, f0.x);
  EXPECT_LT(g.firstCell().y, f0.y);
  EXPECT_GE(g.width(), static_cast<long>(71.0 / 0.05));
  // The origin stays on the lattice.
  const Vec2 o = g.origin();
  EXPECT_NEAR(o.x() / 0.05, std::round(o.x() / 0.05), 1e-9);
  EXPECT_NEAR(o.y() / 0.05, std::round(o.y() / 0.05), 1e-9);
  EXPECT_EQ(g.worldToCell(o), g.firstCell());
  for (const auto& [p, v] : by_world) {
    const CellIndex c = g.worldToCell(p);
    EXPECT_EQ(g.vote(c.x, c.y), v) << p.transpose();
  }
  // Nothing else appeared near the original bounds.
  long observed_near = 0;
  for (long cy = f0.y; cy < f0.y + 60; ++cy)
    for (long cx = f0.x; cx < f0.x + 60; ++cx) observed_near += g.observed(cx, cy);
  long expected_near = 0;
  for (const auto& [c, v] : before) expected_near += c.first < f0.x + 60 && c.second < f0.y + 60;
  EXPECT_EQ(observed_near, expected_near);
}

TEST(VoteGrid, InvalidRaysAddNothingUnlessAskedToBeFree) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const std::vector<float> invalid = {0.0f, nan, -1.0f, inf, 0.0f};
  VoteGrid g;
  g.addScan(Pose2(1.0, 2.0, 0.3), -0.2, 0.1, invalid);
  g.addScan(Pose2(1.0, 2.0, 0.3), -0.2, 0.1, {});
  EXPECT_TRUE(g.empty());
  EXPECT_EQ(g.width(), 0);
  EXPECT_EQ(g.height(), 0);
  EXPECT_EQ(g.count(CellState::Unknown), 0u);

  // With a free range: free votes out to it, no obstacle.
  VoteGrid h;
  h.addScan(Pose2(0.0, 0.0, 0.0), 0.0, 0.0, {0.0f}, 1.0);
  EXPECT_EQ(h.vote(0, 0), 1);
  EXPECT_EQ(h.vote(19, 0), 1);
  EXPECT_FALSE(h.observed(20, 0));  // the end cell of a ray without a return gets nothing
  EXPECT_EQ(h.count(CellState::Obstacle), 0u);
  // Mixed: the valid ray alone votes.
  VoteGrid m;
  m.addScan(Pose2(0.0, 0.0, 0.0), 0.0, kPi / 2, {1.025f, 0.0f});
  EXPECT_EQ(m.vote(20, 0), -3);
  EXPECT_FALSE(m.observed(0, 5));
  EXPECT_EQ(m.height(), 1);
}

TEST(VoteGrid, SameInputSameGrid) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> R(0.5f, 4.0f);
  std::vector<std::vector<float>> scans(5, std::vector<float>(90));
  for (auto& s : scans)
    for (auto& r : s) r = R(rng);
  VoteGrid a, b;
  for (int i = 0; i < 5; ++i) {
    a.addScan(Pose2(0.1 * i, 0.0, 0.05 * i), -kPi / 2, degToRad(2.0), scans[i]);
    b.addScan(Pose2(0.1 * i, 0.0, 0.05 * i), -kPi / 2, degToRad(2.0), scans[i]);
  }
  ASSERT_EQ(a.firstCell(), b.firstCell());
  ASSERT_EQ(a.width(), b.width());
  ASSERT_EQ(a.height(), b.height());
  for (long cy = a.firstCell().y; cy < a.firstCell().y + a.height(); ++cy)
    for (long cx = a.firstCell().x; cx < a.firstCell().x + a.width(); ++cx) ASSERT_EQ(a.vote(cx, cy), b.vote(cx, cy));
}

TEST(VoteGrid, WorldCellConversion) {
  VoteGrid g;
  EXPECT_EQ(g.worldToCell({0.0, 0.0}), (CellIndex{0, 0}));
  EXPECT_EQ(g.worldToCell({0.049, -0.001}), (CellIndex{0, -1}));
  EXPECT_EQ(g.worldToCell({-0.051, 0.1001}), (CellIndex{-2, 2}));
  EXPECT_NEAR(g.cellCenter({-2, 2}).x(), -0.075, 1e-12);
  EXPECT_NEAR(g.cellCenter({-2, 2}).y(), 0.125, 1e-12);
  EXPECT_EQ(g.worldToCell(g.cellCenter({-7, 11})), (CellIndex{-7, 11}));
  EXPECT_NEAR(g.cellCorner({3, -4}).x(), 0.15, 1e-12);
  EXPECT_NEAR(g.cellCorner({3, -4}).y(), -0.2, 1e-12);
  EXPECT_DOUBLE_EQ(g.resolution(), 0.05);
}

TEST(VoteGrid, ValidateRejectsBadOptions) {
  EXPECT_NO_THROW(VoteGridOptions{}.validate());
  auto bad = [](auto change) {
    VoteGridOptions o;
    change(o);
    EXPECT_THROW(o.validate(), InvalidArgument);
    EXPECT_THROW(VoteGrid{o}, InvalidArgument);
  };
  bad([](VoteGridOptions& o) { o.resolution = 0.0; });
  bad([](VoteGridOptions& o) { o.resolution = -0.05; });
  bad([](VoteGridOptions& o) { o.resolution = std::numeric_limits<double>::quiet_NaN(); });
  bad([](VoteGridOptions& o) { o.resolution = std::numeric_limits<double>::infinity(); });
  bad([](VoteGridOptions& o) { o.free_vote = 0; });
  bad([](VoteGridOptions& o) { o.occupied_vote = -3; });
  bad([](VoteGridOptions& o) { o.free_threshold = -5; });  // not above occupied_threshold
  bad([](VoteGridOptions& o) { o.occupied_threshold = -200; });  // below min_vote
  bad([](VoteGridOptions& o) { o.free_threshold = 101; });       // above max_vote
  bad([](VoteGridOptions& o) { o.min_vote = 1; });
  bad([](VoteGridOptions& o) { o.max_vote = -1; });
  bad([](VoteGridOptions& o) { o.max_vote = 40000; });
  bad([](VoteGridOptions& o) { o.min_vote = -40000; });
}

// The stretches of 5 cm columns x in [x0, x1) with no Obstacle cell within one cell of the line y.
int obstacleGaps(const VoteGrid& g, double y, double x0, double x1) {
  int gaps = 0;
  bool previous = true;
  for (double x = x0 + 0.025; x < x1; x += 0.05) {
    const CellIndex c = g.worldToCell({x, y});
    bool hit = false;
    for (long dy = -1; dy <= 1; ++dy) hit |= g.state(c.x, c.y + dy) == CellState::Obstacle;
    gaps += !hit && previous;
    previous = hit;
  }
  return gaps;
}

// The fraction of those columns that have one.
double obstacleColumns(const VoteGrid& g, double y, double x0, double x1) {
  long columns = 0, solid = 0;
  for (double x = x0 + 0.025; x < x1; x += 0.05) {
    const CellIndex c = g.worldToCell({x, y});
    bool hit = false;
    for (long dy = -1; dy <= 1; ++dy) hit |= g.state(c.x, c.y + dy) == CellState::Obstacle;
    ++columns;
    solid += hit;
  }
  return static_cast<double>(solid) / static_cast<double>(columns);
}

// A corridor seen only at grazing incidence (10-40 degrees), with range noise and pose error: both
// walls come out as continuous obstacle lines over the 7 m every scan saw, with free space in front
// of them. Without surface links, neighbour support and the incidence margin (the grid before them)
// each wall was broken in 6 to 15 places (seeds 5-7).
TEST(VoteGrid, WallsSeenAtGrazingIncidenceAreContinuousLines) {
  for (const unsigned seed : {5u, 6u, 7u}) {
    const auto [corridor, g, plain] = testing::driveCorridor(seed);
    for (const double y : {corridor.half_width, -corridor.half_width}) {
      SCOPED_TRACE("seed " + std::to_string(seed) + ", wall y = " + std::to_string(y));
      EXPECT_EQ(obstacleGaps(g, y, 2.0, 9.0), 0);
      long free = 0, columns = 0;
      for (double x = 2.025; x < 9.0; x += 0.05, ++columns)
        free += g.state(g.worldToCell({x, 0.8 * y})) == CellState::Free;
      EXPECT_EQ(free, columns);  // 0.2 m in front of the wall
      EXPECT_GE(obstacleGaps(plain, y, 2.0, 9.0), 5);
    }
  }
}

// Each of the three rules matters: in the corridor driven with a scan every metre (three seeds), the
// walls lose columns without any one of them.
TEST(VoteGrid, SurfaceLinksNeighbourSupportAndIncidenceMarginEachHelp) {
  auto solidity = [](const VoteGridOptions& o) {
    double sum = 0.0;
    for (const unsigned seed : {5u, 6u, 7u}) {
      testing::GrazingCorridor corridor;
      corridor.step = 1.0;
      corridor.seed = seed;
      VoteGrid g(o);
      corridor.drive(g);
      sum += obstacleColumns(g, corridor.half_width, 2.0, 9.0) + obstacleColumns(g, -corridor.half_width, 2.0, 9.0);
    }
    return sum / 6.0;
  };
  const double all = solidity(VoteGridOptions{});
  VoteGridOptions no_links, no_support, fixed_margin;
  no_links.max_surface_gap = 0.0;
  no_support.neighbour_support = false;
  fixed_margin.max_hit_margin = fixed_margin.hit_margin;
  EXPECT_GT(all, 0.95);
  EXPECT_GT(all, solidity(no_links) + 0.1);
  EXPECT_GT(all, solidity(no_support) + 0.02);
  EXPECT_GT(all, solidity(fixed_margin));
  EXPECT_LT(solidity(testing::plainVoteOptions()), 0.7);
}

// One scan of a wall at y = 1.01 with rays at 10-30 degrees to it. The cells whose centres lie 3.5 cm
// in front of its surface (row 19) are within hit_margin (5 cm) of it, and no ray votes them free;
// with a fixed margin along the ray (max_hit_margin = hit_margin) the grazing rays pass them free for
// up to 0.06 / sin(incidence) before they end; with the margin capped at 0.1 m the most grazing ones
// still do. Row 18 (8.5 cm in front) is free either way.
TEST(VoteGrid, HitMarginGrowsAtGrazingIncidence) {
  const double inc = degToRad(0.5), amin = degToRad(10.0);
  std::vector<float> ranges;
  for (double a = amin; a <= degToRad(30.0) + 1e-9; a += inc) ranges.push_back(static_cast<float>(1.01 / std::sin(a)));
  auto freeInRow19 = [&](double max_hit_margin) {
    VoteGridOptions o;
    o.max_hit_margin = max_hit_margin;
    VoteGrid g(o);
    g.addScan(Pose2(0.0, 0.0, 0.0), amin, inc, ranges);
    long n = 0;
    for (long cx = 0; cx < 140; ++cx) n += g.vote(cx, 19) > 0;
    for (long cx = 40; cx < 100; ++cx) {
      EXPECT_GT(g.vote(cx, 18), 0) << cx;  // outside the margin: free
      EXPECT_LT(g.vote(cx, 20), 0) << cx;  // the surface: hit (the returns are linked)
    }
    return n;
  };
  const long fixed = freeInRow19(0.05), capped = freeInRow19(0.1), grown = freeInRow19(1.0);
  EXPECT_GT(fixed, 40);
  EXPECT_GT(capped, 0);
  EXPECT_LT(capped, fixed);
  EXPECT_EQ(grown, 0);
}

// Returns on one surface are linked (the cells between them are hit), those across a depth jump are
// not: a box face at x = 1 in front of a wall at x = 1.3, seen by one scan.
TEST(VoteGrid, SurfaceLinksJoinOneSurfaceButNotADepthJump) {
  const double inc = degToRad(0.5), amin = degToRad(-10.0);
  std::vector<float> ranges;
  for (int k = 0; k <= 40; ++k) {
    const double a = amin + k * inc;
    ranges.push_back(static_cast<float>((k <= 20 ? 1.0 : 1.3) / std::cos(a)));
  }
  VoteGrid g;
  g.addScan(Pose2(0.0, 0.0, 0.0), amin, inc, ranges);
  // Box face: x = 1.0 is cell column 20 (boundary: 1.0 / 0.05 may round either way) or 19; wall
  // x = 1.3: column 26. Every row the box face spans (y in [-0.176, 0]) is hit, and so is the wall's.
  for (long cy = g.worldToCell({1.0, -0.17}).y; cy <= g.worldToCell({1.0, -0.005}).y; ++cy)
    EXPECT_TRUE(g.vote(19, cy) < 0 || g.vote(20, cy) < 0) << cy;
  for (long cy = g.worldToCell({1.3, 0.015}).y; cy <= g.worldToCell({1.3, 0.225}).y; ++cy)
    EXPECT_LT(g.vote(26, cy), 0) << cy;
  // Between the box's last return (1.0, 0) and the wall's first (1.3, 0.011): nothing is hit.
  for (long cx = 21; cx <= 25; ++cx)
    for (long cy = -1; cy <= 0; ++cy) EXPECT_GE(g.vote(cx, cy), 0) << cx << "," << cy;
  // At 15-20 degrees incidence and 4.4-5.8 m the returns fall 11-20 cm apart along a wall: without
  // links the wall is dots, with them a line of every cell between the first and the last return.
  VoteGridOptions no_links;
  no_links.max_surface_gap = 0.0;
  std::vector<float> far;
  const double a0 = degToRad(15.0);
  for (int k = 0; k <= 10; ++k) far.push_back(static_cast<float>(1.51 / std::sin(a0 + k * inc)));
  VoteGrid linked, dotted(no_links);
  linked.addScan(Pose2(0.0, 0.0, 0.0), a0, inc, far);
  dotted.addScan(Pose2(0.0, 0.0, 0.0), a0, inc, far);
  long linked_cells = 0, dotted_cells = 0;
  for (long cx = 0; cx < 150; ++cx) {
    linked_cells += linked.vote(cx, 30) < 0;
    dotted_cells += dotted.vote(cx, 30) < 0;
  }
  const long first = g.worldToCell({1.51 / std::tan(a0 + 10 * inc), 0}).x, last = g.worldToCell({1.51 / std::tan(a0), 0}).x;
  const long span = last - first + 1;
  EXPECT_EQ(span, 31);
  EXPECT_EQ(linked_cells, span);
  EXPECT_EQ(dotted_cells, 11);
}

// A cell with one sighting is an obstacle when a neighbour has one from another observation (or is an
// obstacle by its own vote), not when the neighbour's sighting is from the same observation.
TEST(VoteGrid, NeighbourSupportNeedsAnotherObservation) {
  const Vec2 o(0.025, 0.025), a(0.525, 0.025), b(0.575, 0.075);  // a: cell (10, 0), b: cell (11, 1)
  VoteGrid two;
  two.addRay(o, a, true);
  EXPECT_EQ(two.state(10, 0), CellState::Unknown);
  two.addRay(o, b, true);  // a second observation, diagonally next to the first
  EXPECT_EQ(two.vote(10, 0), -3);
  EXPECT_EQ(two.vote(11, 1), -3);
  EXPECT_EQ(two.state(10, 0), CellState::Obstacle);
  EXPECT_EQ(two.state(11, 1), CellState::Obstacle);
  EXPECT_EQ(two.count(CellState::Obstacle), 2u);

  VoteGridOptions off;
  off.neighbour_support = false;
  VoteGrid plain(off);
  plain.addRay(o, a, true);
  plain.addRay(o, b, true);
  EXPECT_EQ(plain.count(CellState::Obstacle), 0u);

  // One scan whose two rays end in those two cells: one observation, both unknown.
  const double bearing = std::atan2(b.y() - o.y(), b.x() - o.x());
  const std::vector<float> both = {0.5f, static_cast<float>((b - o).norm())};
  VoteGrid one;
  one.addScan(Pose2(o.x(), o.y(), 0.0), 0.0, bearing, both);
  EXPECT_EQ(one.vote(10, 0), -3);
  EXPECT_EQ(one.vote(11, 1), -3);
  EXPECT_EQ(one.count(CellState::Obstacle), 0u);
  // A scan that sees only a, then that scan again: a is an obstacle by its own vote (-6) and b, hit
  // by the second scan only, next to it (the same last observation, but a strong neighbour).
  VoteGrid strong;
  strong.addRay(o, a, true);
  strong.addScan(Pose2(o.x(), o.y(), 0.0), 0.0, bearing, both);
  EXPECT_EQ(strong.vote(10, 0), -6);
  EXPECT_EQ(strong.state(11, 1), CellState::Obstacle);
  // A sighting outweighed by free passes (-3 + 1) is not supported.
  VoteGrid passed;
  passed.addRay(o, a, true);
  passed.addRay(o, b, true);
  passed.addRay({0.575, -0.3}, {0.575, 0.5}, false);  // passes cell (11, 1) free
  EXPECT_EQ(passed.vote(11, 1), -2);
  EXPECT_EQ(passed.state(11, 1), CellState::Unknown);
  EXPECT_EQ(passed.state(10, 0), CellState::Unknown);  // its only neighbour with a sighting lost it
}

// Section 2.3 with the new rules: a person 0.4 m wide, 1 m ahead, seen in one scan (a line of cells
// linked into one surface) is not painted into the map; seen in two scans it is, and the scans that
// then see the wall behind it remove it again.
TEST(VoteGrid, APersonSeenOnceIsNotPaintedAndFadesWhenSeenTwice) {
  const double inc = degToRad(0.5), amin = -degToRad(11.0);
  std::vector<float> person, wall;
  for (double a = amin; a <= -amin + 1e-9; a += inc) {
    person.push_back(static_cast<float>(1.0 / std::cos(a)));
    wall.push_back(static_cast<float>(3.0 / std::cos(a)));
  }
  const Pose2 sensor(0.0, 0.0, 0.0);
  auto obstaclesNear = [](const VoteGrid& g) {  // obstacle cells with x < 2 m
    long n = 0;
    for (long cy = -10; cy <= 10; ++cy)
      for (long cx = 0; cx < 40; ++cx) n += g.state(cx, cy) == CellState::Obstacle;
    return n;
  };
  VoteGrid g;
  g.addScan(sensor, amin, inc, person);
  EXPECT_GE(g.count(CellState::Unknown), 1u);
  EXPECT_EQ(obstaclesNear(g), 0);
  g.addScan(sensor, amin, inc, person);
  EXPECT_GE(obstaclesNear(g), 8);  // 0.4 m of cells
  int passes = 0;
  while (obstaclesNear(g) > 0 && passes < 20) {
    g.addScan(sensor, amin, inc, wall);
    ++passes;
  }
  EXPECT_LE(passes, 2);  // -6 -> -4: one net sighting each, all from the same (last) observation
  EXPECT_GT(g.count(CellState::Obstacle), 0u);  // the wall at 3 m
}

TEST(VoteGrid, NewOptionsAreValidated) {
  auto bad = [](auto change) {
    VoteGridOptions o;
    change(o);
    EXPECT_THROW(o.validate(), InvalidArgument);
    EXPECT_THROW(VoteGrid{o}, InvalidArgument);
  };
  bad([](VoteGridOptions& o) { o.max_hit_margin = 0.04; });  // below hit_margin
  bad([](VoteGridOptions& o) { o.max_hit_margin = std::numeric_limits<double>::infinity(); });
  bad([](VoteGridOptions& o) { o.max_surface_gap = -0.1; });
  bad([](VoteGridOptions& o) { o.max_surface_gap = std::numeric_limits<double>::quiet_NaN(); });
  VoteGridOptions ok;
  ok.hit_margin = ok.max_hit_margin = 0.0;
  ok.max_surface_gap = 0.0;
  EXPECT_NO_THROW(ok.validate());
}

TEST(VoteGrid, BadRaysAndScansThrow) {
  VoteGrid g;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(g.addRay({nan, 0.0}, {1.0, 0.0}, true), InvalidArgument);
  EXPECT_THROW(g.addRay({0.0, 0.0}, {1.0, std::numeric_limits<double>::infinity()}, true), InvalidArgument);
  EXPECT_THROW(g.addRay({0.0, 0.0}, {1e6, 1e6}, true), InvalidArgument);  // far past kMaxCells
  EXPECT_THROW(g.addScan(Pose2(0, 0, 0), 0.0, 0.1, {1.0f}, -1.0), InvalidArgument);
  EXPECT_THROW(g.addScan(Pose2(0, 0, 0), nan, 0.1, {1.0f}), InvalidArgument);
  EXPECT_THROW(g.addScan(Pose2(nan, 0, 0), 0.0, 0.1, {1.0f}), InvalidArgument);
  EXPECT_TRUE(g.empty());  // nothing was voted by the refused calls
}

}  // namespace
}  // namespace selfloc
