#include "engine/grid/vectorize.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <iostream>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "engine/error.h"
#include "engine/grid/occupancy_grid.h"
#include "engine/grid/vote_grid.h"
#include "grazing_corridor.h"

namespace selfloc {
namespace {

constexpr double kRes = 0.05;
const double kTwoDeg = degToRad(2.0);

// ---- Rendering ------------------------------------------------------------------------------------

// A grid of w x h cells whose state is state_at(centre of the cell) in world metres.
OccupancyGrid render(const Vec2& origin, long w, long h, const std::function<CellState(const Vec2&)>& state_at) {
  OccupancyGrid g;
  g.resolution = kRes;
  g.origin = origin;
  g.width = w;
  g.height = h;
  g.cells.resize(static_cast<std::size_t>(w * h));
  for (long y = 0; y < h; ++y)
    for (long x = 0; x < w; ++x) g.cells[static_cast<std::size_t>(y * w + x)] = state_at(g.cellCenter(x, y));
  return g;
}

void setCell(OccupancyGrid& g, long x, long y, CellState s) { g.cells[static_cast<std::size_t>(y * g.width + x)] = s; }

bool insidePolygon(const std::vector<Vec2>& poly, const Vec2& p) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Vec2 &a = poly[i], &b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
      in = !in;
  }
  return in;
}

double pointSegmentDistance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (a + t * ab - p).norm();
}

// A room: free inside the polygon (counter-clockwise), obstacle in a band of `wall` metres around it,
// unknown beyond (as a vote grid is behind walls the laser never passed).
std::function<CellState(const Vec2&)> room(const std::vector<Vec2>& poly, double wall) {
  return [poly, wall](const Vec2& p) {
    if (insidePolygon(poly, p)) return CellState::Free;
    for (std::size_t i = 0; i < poly.size(); ++i)
      if (pointSegmentDistance(p, poly[i], poly[(i + 1) % poly.size()]) <= wall) return CellState::Obstacle;
    return CellState::Unknown;
  };
}

// The true walls of a room: its edges in counter-clockwise order, so the inside (free) is on the left.
std::vector<Segment> wallsOf(const std::vector<Vec2>& poly) {
  std::vector<Segment> s;
  for (std::size_t i = 0; i < poly.size(); ++i) s.push_back({poly[i], poly[(i + 1) % poly.size()]});
  return s;
}

std::vector<Vec2> rotated(const std::vector<Vec2>& poly, double angle, const Vec2& about) {
  const Pose2 T(about.x(), about.y(), angle);
  std::vector<Vec2> out;
  for (const Vec2& p : poly) out.push_back(T.apply(p - about));
  return out;
}

// ---- Checks ---------------------------------------------------------------------------------------

// The segment that matches a true wall: direction within 2 degrees (so the free side is on the same
// side), both endpoints within `tol_cells` cells. Index into `found`, or -1.
long matchOf(const Segment& wall, const std::vector<Segment>& found, double tol_cells = 1.5) {
  for (std::size_t i = 0; i < found.size(); ++i) {
    const Segment& s = found[i];
    if (directionDifference(s.direction(), wall.direction()) > kTwoDeg) continue;
    if ((s.a - wall.a).norm() <= tol_cells * kRes && (s.b - wall.b).norm() <= tol_cells * kRes)
      return static_cast<long>(i);
  }
  return -1;
}

std::string describe(const std::vector<Segment>& segs) {
  std::string out;
  for (const Segment& s : segs)
    out += "  (" + std::to_string(s.a.x()) + ", " + std::to_string(s.a.y()) + ") -> (" + std::to_string(s.b.x()) +
           ", " + std::to_string(s.b.y()) + ")  dir " + std::to_string(radToDeg(s.direction())) + " deg\n";
  return out;
}

// Every true wall is matched by its own segment, and every segment found is one of the walls.
void expectWalls(const std::vector<Segment>& walls, const std::vector<Segment>& found) {
  std::vector<int> used(found.size(), 0);
  for (const Segment& w : walls) {
    const long i = matchOf(w, found);
    EXPECT_GE(i, 0) << "wall (" << w.a.transpose() << ") -> (" << w.b.transpose() << ") not found in\n"
                    << describe(found);
    if (i >= 0) ++used[static_cast<std::size_t>(i)];
  }
  for (std::size_t i = 0; i < found.size(); ++i)
    EXPECT_EQ(used[i], 1) << "segment " << i << " matches " << used[i] << " walls:\n" << describe(found);
}

// No two segments cover the same stretch of wall (same direction, same line, overlapping).
void expectNoDuplicates(const std::vector<Segment>& segs) {
  for (std::size_t i = 0; i < segs.size(); ++i)
    for (std::size_t j = i + 1; j < segs.size(); ++j) {
      const Segment &s = segs[i], &t = segs[j];
      if (directionDifference(s.direction(), t.direction()) > degToRad(5.0)) continue;
      const Vec2 u = s.unitDirection(), n(-u.y(), u.x());
      if (std::abs(n.dot(t.midpoint() - s.a)) > kRes) continue;
      const double t0 = u.dot(t.a - s.a), t1 = u.dot(t.b - s.a);
      const double overlap = std::min(s.length(), std::max(t0, t1)) - std::max(0.0, std::min(t0, t1));
      EXPECT_LE(overlap, kRes) << "segments " << i << " and " << j << " overlap:\n" << describe(segs);
    }
}

// ---- OccupancyGrid and occupancyOf -------------------------------------------------------------------

TEST(OccupancyGrid, AtIsUnknownOutsideAndCellCenterUsesTheOrigin) {
  OccupancyGrid g;
  g.origin = {1.0, -2.0};
  g.width = 3;
  g.height = 2;
  g.cells.assign(6, CellState::Free);
  g.cells[5] = CellState::Obstacle;  // (2, 1): row-major, row 0 lowest
  EXPECT_EQ(g.at(2, 1), CellState::Obstacle);
  EXPECT_EQ(g.at(0, 0), CellState::Free);
  EXPECT_EQ(g.at(-1, 0), CellState::Unknown);
  EXPECT_EQ(g.at(3, 0), CellState::Unknown);
  EXPECT_EQ(g.at(0, 2), CellState::Unknown);
  EXPECT_EQ(g.at(0, -1), CellState::Unknown);
  EXPECT_NEAR(g.cellCenter(2, 1).x(), 1.125, 1e-12);
  EXPECT_NEAR(g.cellCenter(2, 1).y(), -1.925, 1e-12);
  EXPECT_FALSE(g.empty());
  EXPECT_TRUE(OccupancyGrid{}.empty());
  EXPECT_NO_THROW(g.validate());
  g.cells.pop_back();
  EXPECT_THROW(g.validate(), InvalidArgument);
  EXPECT_THROW(vectorizeGrid(g), InvalidArgument);
  g.cells.push_back(CellState::Free);
  g.resolution = 0.0;
  EXPECT_THROW(g.validate(), InvalidArgument);
}

TEST(OccupancyGrid, OccupancyOfAgreesWithTheVoteGridCellByCell) {
  VoteGrid vg;
  // Two scans of a room corner and a ray with no return: free, obstacle and unknown cells, at
  // negative cell indices too.
  std::vector<float> ranges(181);
  for (int k = 0; k < 181; ++k) ranges[k] = static_cast<float>(1.5 + 0.4 * std::sin(0.1 * k));
  for (const Pose2& p : {Pose2(-1.0, 0.3, 0.4), Pose2(-0.7, 0.1, 0.45), Pose2(-0.8, 0.2, 0.5)})
    vg.addScan(p, -std::numbers::pi / 2, std::numbers::pi / 180, ranges, 0.0);
  vg.addRay({-1.0, 0.3}, {-3.0, -1.2}, false);
  ASSERT_GT(vg.count(CellState::Free), 100u);
  ASSERT_GT(vg.count(CellState::Obstacle), 20u);
  ASSERT_GT(vg.count(CellState::Unknown), 100u);

  const OccupancyGrid g = occupancyOf(vg);
  ASSERT_EQ(g.width, vg.width());
  ASSERT_EQ(g.height, vg.height());
  EXPECT_EQ(g.resolution, vg.resolution());
  EXPECT_EQ(g.origin, vg.origin());
  const CellIndex c0 = vg.firstCell();
  std::size_t checked = 0;
  for (long y = -1; y <= g.height; ++y)
    for (long x = -1; x <= g.width; ++x) {
      ASSERT_EQ(g.at(x, y), vg.state(c0.x + x, c0.y + y)) << x << ", " << y;
      ++checked;
    }
  EXPECT_EQ(checked, static_cast<std::size_t>((g.width + 2) * (g.height + 2)));
  EXPECT_NEAR((g.cellCenter(7, 3) - vg.cellCenter({c0.x + 7, c0.y + 3})).norm(), 0.0, 1e-12);

  const OccupancyGrid e = occupancyOf(VoteGrid{});
  EXPECT_TRUE(e.empty());
  EXPECT_TRUE(e.cells.empty());
  EXPECT_TRUE(vectorizeGrid(e).empty());
}

// ---- Vectorization ---------------------------------------------------------------------------------

TEST(Vectorize, OptionsAreValidated) {
  const OccupancyGrid g = render({0, 0}, 4, 4, [](const Vec2&) { return CellState::Free; });
  EXPECT_NO_THROW(VectorizeOptions{}.validate());
  auto bad = [&](auto change) {
    VectorizeOptions o;
    change(o);
    EXPECT_THROW(o.validate(), InvalidArgument);
    EXPECT_THROW(vectorizeGrid(g, o), InvalidArgument);
  };
  bad([](VectorizeOptions& o) { o.min_length = -0.1; });
  bad([](VectorizeOptions& o) { o.min_length = std::nan(""); });
  bad([](VectorizeOptions& o) { o.max_line_distance = 0.0; });
  bad([](VectorizeOptions& o) { o.max_line_distance = INFINITY; });
  bad([](VectorizeOptions& o) { o.max_angle_difference = 0.0; });
  bad([](VectorizeOptions& o) { o.max_angle_difference = 4.0; });
  bad([](VectorizeOptions& o) { o.min_cells = 1; });
}

TEST(Vectorize, NothingInAllFreeAllUnknownOrAllObstacleGrids) {
  for (CellState s : {CellState::Free, CellState::Unknown, CellState::Obstacle}) {
    const OccupancyGrid g = render({-1.3, 2.1}, 120, 90, [s](const Vec2&) { return s; });
    EXPECT_TRUE(vectorizeGrid(g).empty()) << static_cast<int>(s);
  }
  // Obstacles next to unknown cells only: nobody saw that surface.
  const OccupancyGrid g = render({0, 0}, 100, 100, [](const Vec2& p) {
    return p.x() < 2.5 ? CellState::Obstacle : CellState::Unknown;
  });
  EXPECT_TRUE(vectorizeGrid(g).empty());
}

// A room aligned with the cells: the walls come out exactly on the cell sides between the obstacle
// and the free cells (the wall surface), not half a cell in, on the obstacle cells' centres.
TEST(Vectorize, AlignedRoomLiesExactlyOnTheWallSurface) {
  const std::vector<Vec2> poly = {{0, 0}, {3, 0}, {3, 2}, {0, 2}};
  const OccupancyGrid g = render({-0.5, -0.5}, 80, 60, room(poly, 0.15));
  const std::vector<Segment> found = vectorizeGrid(g);
  ASSERT_EQ(found.size(), 4u) << describe(found);
  for (const Segment& w : wallsOf(poly)) {
    const long i = matchOf(w, found, 1e-6 / kRes);
    EXPECT_GE(i, 0) << "wall (" << w.a.transpose() << ") -> (" << w.b.transpose() << ") not exact in\n"
                    << describe(found);
  }
}

TEST(Vectorize, RectangularRoomOffTheLattice) {
  const std::vector<Vec2> poly = {{0.013, 0.021}, {4.2, 0.021}, {4.2, 3.117}, {0.013, 3.117}};
  const OccupancyGrid g = render({-0.537, -0.511}, 110, 90, room(poly, 0.15));
  const std::vector<Segment> found = vectorizeGrid(g);
  expectWalls(wallsOf(poly), found);
  expectNoDuplicates(found);
  for (const Segment& s : found) {  // the free side is on the left: just left of the middle is free
    const Vec2 u = s.unitDirection(), n(-u.y(), u.x());
    const Vec2 left = s.midpoint() + 0.5 * kRes * n, right = s.midpoint() - 0.5 * kRes * n;
    const long lx = static_cast<long>(std::floor((left.x() - g.origin.x()) / kRes));
    const long ly = static_cast<long>(std::floor((left.y() - g.origin.y()) / kRes));
    const long rx = static_cast<long>(std::floor((right.x() - g.origin.x()) / kRes));
    const long ry = static_cast<long>(std::floor((right.y() - g.origin.y()) / kRes));
    EXPECT_EQ(g.at(lx, ly), CellState::Free);
    EXPECT_EQ(g.at(rx, ry), CellState::Obstacle);
  }
}

TEST(Vectorize, LShapedRoom) {
  // Counter-clockwise, with a reflex corner at (2.4, 1.8).
  const std::vector<Vec2> poly = {{0, 0}, {4.1, 0}, {4.1, 1.8}, {2.4, 1.8}, {2.4, 3.6}, {0, 3.6}};
  const OccupancyGrid g = render({-0.41, -0.33}, 110, 90, room(poly, 0.2));
  const std::vector<Segment> found = vectorizeGrid(g);
  expectWalls(wallsOf(poly), found);
  expectNoDuplicates(found);
}

TEST(Vectorize, RotatedRectangleAt30Degrees) {
  const std::vector<Vec2> rect = {{0, 0}, {3.5, 0}, {3.5, 2.2}, {0, 2.2}};
  const std::vector<Vec2> poly = rotated(rect, degToRad(30.0), {1.75, 1.1});
  const OccupancyGrid g = render({-1.1, -1.4}, 110, 110, room(poly, 0.15));
  const std::vector<Segment> found = vectorizeGrid(g);
  expectWalls(wallsOf(poly), found);
  expectNoDuplicates(found);
}

// A straight wall at every angle (in 7-degree steps) through a disc of free space: one segment along
// it, with the free side on its left, however the staircase of its cells falls.
TEST(Vectorize, StraightWallAtEveryAngle) {
  const Vec2 c(2.013, 1.987);
  for (int deg = 0; deg < 360; deg += 7) {
    const double th = degToRad(deg);
    const Vec2 u(std::cos(th), std::sin(th)), n(-u.y(), u.x());  // free on the left of u
    const OccupancyGrid g = render({0, 0}, 80, 80, [&](const Vec2& p) {
      const double side = n.dot(p - c);
      if ((p - c).norm() > 1.9) return CellState::Unknown;
      return side > 0 ? CellState::Free : side > -0.2 ? CellState::Obstacle : CellState::Unknown;
    });
    const std::vector<Segment> found = vectorizeGrid(g);
    ASSERT_EQ(found.size(), 1u) << deg << " deg:\n" << describe(found);
    const Segment& s = found[0];
    EXPECT_LE(directionDifference(s.direction(), th), kTwoDeg) << deg << " deg:\n" << describe(found);
    EXPECT_LE(std::abs(n.dot(s.midpoint() - c)), 0.5 * kRes) << deg << " deg";
    EXPECT_GE(s.length(), 3.8 - 4 * kRes) << deg << " deg";
  }
}

// A vote grid leaves the cell in each step of a slanted wall's staircase unknown (the free cells with
// obstacles on two sides): by default they count as free and the wall is one segment; without that
// every step cuts its surface into pieces too short to keep.
TEST(Vectorize, UnknownCellsInTheStepsOfAStaircase) {
  const double th = degToRad(21.0);
  const Vec2 u(std::cos(th), std::sin(th)), n(-u.y(), u.x()), c(2.0, 1.5);
  OccupancyGrid g = render({0, 0}, 80, 60, [&](const Vec2& p) {
    const double side = n.dot(p - c);
    return side > 0 ? CellState::Free : side > -0.2 ? CellState::Obstacle : CellState::Unknown;
  });
  const OccupancyGrid clean = g;
  int steps = 0;
  for (long y = 0; y < g.height; ++y)
    for (long x = 0; x < g.width; ++x) {
      const int obstacle_sides = (clean.at(x + 1, y) == CellState::Obstacle) + (clean.at(x - 1, y) == CellState::Obstacle) +
                                 (clean.at(x, y + 1) == CellState::Obstacle) + (clean.at(x, y - 1) == CellState::Obstacle);
      if (clean.at(x, y) == CellState::Free && obstacle_sides >= 2) setCell(g, x, y, CellState::Unknown), ++steps;
    }
  ASSERT_GT(steps, 20);
  const std::vector<Segment> found = vectorizeGrid(g);
  ASSERT_EQ(found.size(), 1u) << describe(found);
  EXPECT_LE(directionDifference(found[0].direction(), th), kTwoDeg);
  EXPECT_GT(found[0].length(), 3.5);
  VectorizeOptions strict;
  strict.fill_unknown_gaps = false;
  strict.fill_seams = false;  // a step cell has an obstacle on one side and free opposite: a seam too
  const std::vector<Segment> broken = vectorizeGrid(g, strict);
  for (const Segment& s : broken) EXPECT_LT(s.length(), 1.0) << describe(broken);
  // And the filling does not move a clean wall: same segments either way.
  const std::vector<Segment> a = vectorizeGrid(clean), b = vectorizeGrid(clean, strict);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].a, b[i].a);
}

// A wall (row 40, x = 10 .. 69) with free space below and unknown above, broken by unknown gaps of
// one (x = 25), two (40, 41) and three (55 .. 57) cells: the closing joins the first two, not the
// third; without it every gap cuts the wall. Free cells are never closed: the same gaps seen through
// (free) cut it whatever the option.
TEST(Vectorize, ClosingJoinsObstacleGapsOfOneOrTwoUnknownCells) {
  auto wall = [](CellState gap) {
    OccupancyGrid g = render({0, 0}, 80, 60, [](const Vec2& p) {
      return p.y() < 40 * kRes ? CellState::Free : CellState::Unknown;
    });
    for (long x = 10; x < 70; ++x) setCell(g, x, 40, CellState::Obstacle);
    for (const long x : {25L, 40L, 41L, 55L, 56L, 57L}) setCell(g, x, 40, gap);
    return g;
  };
  // The wall's segments: its lower face (y = 2), directed -x (free below, on the left), by x.
  auto along = [](const std::vector<Segment>& found) {
    std::vector<Segment> out;
    for (const Segment& s : found)
      if (std::abs(s.midpoint().y() - 2.0) < 0.01 && directionDifference(s.direction(), std::numbers::pi) < kTwoDeg)
        out.push_back(s);
    std::sort(out.begin(), out.end(), [](const Segment& p, const Segment& q) { return p.b.x() < q.b.x(); });
    return out;
  };
  const std::vector<Segment> closed = along(vectorizeGrid(wall(CellState::Unknown)));
  ASSERT_EQ(closed.size(), 2u) << describe(closed);
  EXPECT_NEAR(closed[0].b.x(), 10 * kRes, 1e-9);
  EXPECT_NEAR(closed[0].a.x(), 55 * kRes, 1e-9);
  EXPECT_NEAR(closed[1].b.x(), 58 * kRes, 1e-9);
  EXPECT_NEAR(closed[1].a.x(), 70 * kRes, 1e-9);
  VectorizeOptions open;
  open.close_obstacle_gaps = false;
  EXPECT_EQ(along(vectorizeGrid(wall(CellState::Unknown), open)).size(), 4u);
  EXPECT_EQ(along(vectorizeGrid(wall(CellState::Free))).size(), 4u);
}

// A seam of unknown cells (row 39, x = 20 .. 49) between the free space and a wall (row 40): with
// fill_seams the wall is one segment along its whole length, without it the seam cuts it out.
TEST(Vectorize, SeamsOfUnknownCellsInFrontOfAWallAreFilled) {
  OccupancyGrid g = render({0, 0}, 80, 60, [](const Vec2& p) {
    return p.y() < 40 * kRes ? CellState::Free : p.y() < 45 * kRes ? CellState::Obstacle : CellState::Unknown;
  });
  for (long x = 20; x < 50; ++x) setCell(g, x, 39, CellState::Unknown);
  const std::vector<Segment> filled = vectorizeGrid(g);
  ASSERT_EQ(filled.size(), 1u) << describe(filled);
  EXPECT_NEAR(filled[0].length(), 80 * kRes, 1e-9);
  EXPECT_NEAR(filled[0].a.y(), 2.0, 1e-9);
  VectorizeOptions no_seams;
  no_seams.fill_seams = false;
  const std::vector<Segment> cut = vectorizeGrid(g, no_seams);
  ASSERT_EQ(cut.size(), 2u) << describe(cut);
  for (const Segment& s : cut) EXPECT_LE(s.length(), 31 * kRes + 1e-9);  // 20 and 30 cells, and the corner
  EXPECT_LT(cut[0].length() + cut[1].length(), 52 * kRes);
}

// End to end: the vote grid of a corridor seen only at grazing incidence (tests/engine/
// grazing_corridor.h) vectorizes into one segment along each wall, over the 13 m the scans saw;
// the grid and vectorizer before surface links, neighbour support, the incidence margin, the
// closing and the seams gave pieces of at most 3.6 m (seeds 5-7).
TEST(Vectorize, GrazingCorridorIsOneSegmentPerWall) {
  for (const unsigned seed : {5u, 6u, 7u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const auto [corridor, g, plain] = testing::driveCorridor(seed);
    VectorizeOptions before;
    before.close_obstacle_gaps = false;
    before.fill_seams = false;
    const std::vector<Segment> found = vectorizeGrid(occupancyOf(g)), old = vectorizeGrid(occupancyOf(plain), before);
    auto longestAlong = [](const Segment& wall, const std::vector<Segment>& segments) {
      double longest = 0.0;
      for (const Segment& s : segments)
        if (directionDifference(s.direction(), wall.direction()) < kTwoDeg && std::abs(s.midpoint().y() - wall.a.y()) < 0.1)
          longest = std::max(longest, s.length());
      return longest;
    };
    for (const Segment& wall : corridor.walls()) {
      EXPECT_GT(longestAlong(wall, found), 12.0) << describe(found);
      EXPECT_LT(longestAlong(wall, old), 5.0);
    }
  }
}

TEST(Vectorize, ThinWallGivesTwoOppositeSegments) {
  // Free everywhere in the grid but one row of 60 obstacle cells: y = 40, x = 20 .. 79.
  OccupancyGrid g = render({0.3, -0.2}, 100, 80, [](const Vec2&) { return CellState::Free; });
  for (long x = 20; x < 80; ++x) setCell(g, x, 40, CellState::Obstacle);
  const std::vector<Segment> found = vectorizeGrid(g);
  ASSERT_EQ(found.size(), 2u) << describe(found);
  const Vec2 o = g.origin;
  // The top face runs +x (free above, on the left), the bottom face -x, one cell apart.
  const Segment top{o + kRes * Vec2(20, 41), o + kRes * Vec2(80, 41)};
  const Segment bottom{o + kRes * Vec2(80, 40), o + kRes * Vec2(20, 40)};
  expectWalls({top, bottom}, found);
  EXPECT_NEAR(directionDifference(found[0].direction(), found[1].direction()), std::numbers::pi, kTwoDeg);
}

TEST(Vectorize, ThinDiagonalWallIsOneSurfacePerSide) {
  // A 1-cell staircase at 45 degrees: cells touch only at corners, the surface follows them.
  OccupancyGrid g = render({0, 0}, 80, 80, [](const Vec2&) { return CellState::Free; });
  for (long i = 10; i < 70; ++i) setCell(g, i, i, CellState::Obstacle);
  const std::vector<Segment> found = vectorizeGrid(g);
  ASSERT_EQ(found.size(), 2u) << describe(found);
  EXPECT_NEAR(directionDifference(found[0].direction(), found[1].direction()), std::numbers::pi, kTwoDeg);
  for (const Segment& s : found) {
    EXPECT_NEAR(s.orientation(), std::numbers::pi / 4, kTwoDeg);
    EXPECT_GT(s.length(), 58 * std::numbers::sqrt2 * kRes);
  }
}

TEST(Vectorize, NoiseCellsDoNotMakeOrBreakWalls) {
  const std::vector<Vec2> poly = {{0, 0}, {4.6, 0}, {4.6, 3.3}, {0, 3.3}};
  for (int trial = 0; trial < 12; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    const std::vector<Vec2> shape = rotated(poly, degToRad(-12.0 + 11.0 * trial), {2.3, 1.65});
    OccupancyGrid g = render({-1.0, -1.6}, 130, 130, room(shape, 0.2));
    std::mt19937 rng(static_cast<unsigned>(7 + trial));
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const OccupancyGrid clean = g;
    auto all4 = [&](long x, long y, CellState s) {
      return clean.at(x + 1, y) == s && clean.at(x - 1, y) == s && clean.at(x, y + 1) == s && clean.at(x, y - 1) == s;
    };
    int specks = 0, holes = 0, bumps = 0;
    for (long y = 0; y < g.height; ++y)
      for (long x = 0; x < g.width; ++x) {
        const CellState s = clean.at(x, y);
        // Specks in the room (a person seen once, a chair leg) away from the walls.
        if (s == CellState::Free && u(rng) < 0.01) {
          bool near_wall = false;
          for (long dy = -3; dy <= 3; ++dy)
            for (long dx = -3; dx <= 3; ++dx) near_wall |= clean.at(x + dx, y + dy) != CellState::Free;
          if (!near_wall) setCell(g, x, y, CellState::Obstacle), ++specks;
        }
        // Free holes inside the walls.
        if (s == CellState::Obstacle && all4(x, y, CellState::Obstacle) && u(rng) < 0.03)
          setCell(g, x, y, CellState::Free), ++holes;
      }
    // 1-cell bumps on the wall surface, each with no other change within two cells.
    for (long y = 0; y < g.height; ++y)
      for (long x = 0; x < g.width; ++x)
        if (clean.at(x, y) == CellState::Free && !all4(x, y, CellState::Free) && u(rng) < 0.06) {
          bool isolated = true;
          for (long dy = -2; dy <= 2; ++dy)
            for (long dx = -2; dx <= 2; ++dx) isolated &= g.at(x + dx, y + dy) == clean.at(x + dx, y + dy);
          if (isolated) setCell(g, x, y, CellState::Obstacle), ++bumps;
        }
    ASSERT_GT(specks, 20);
    ASSERT_GT(holes, 10);
    ASSERT_GE(bumps, 6);
    const std::vector<Segment> found = vectorizeGrid(g);
    expectWalls(wallsOf(shape), found);
    expectNoDuplicates(found);
  }
}

// Two walls that meet at 160 degrees stay two segments; so do the sides of a pillar in the room.
TEST(Vectorize, ShallowBendAndPillar) {
  const std::vector<Vec2> poly = {{0, 0}, {1.6, 0}, {3.1, 0.546}, {3.1, 2.4}, {0, 2.4}};  // bend of 20 deg
  const std::vector<Vec2> pillar = {{1.2, 1.0}, {1.2, 1.5}, {1.8, 1.5}, {1.8, 1.0}};  // clockwise: seen from outside
  const auto in_room = room(poly, 0.15);
  const OccupancyGrid g = render({-0.42, -0.37}, 80, 65, [&](const Vec2& p) {
    const CellState s = in_room(p);
    return s == CellState::Free && insidePolygon(pillar, p) ? CellState::Obstacle : s;
  });
  std::vector<Segment> walls = wallsOf(poly);
  for (const Segment& w : wallsOf(pillar)) walls.push_back(w);
  const std::vector<Segment> found = vectorizeGrid(g);
  expectWalls(walls, found);
}

// Random blobs of obstacle in free space: whatever the shapes, every segment has free cells just on
// its left and obstacle cells just on its right along (nearly) all of its length.
TEST(Vectorize, RandomBlobsKeepTheFreeSideOnTheLeft) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec2> centres;
  std::vector<double> radii;
  for (int k = 0; k < 40; ++k) centres.push_back({0.5 + 9.0 * u(rng), 0.5 + 9.0 * u(rng)}), radii.push_back(0.1 + 0.6 * u(rng));
  const OccupancyGrid g = render({0, 0}, 200, 200, [&](const Vec2& p) {
    for (std::size_t k = 0; k < centres.size(); ++k) {
      const Vec2 d = p - centres[k];
      // Ellipses and squares alternately, for curved and straight sides.
      const double r = k % 2 ? std::hypot(d.x(), 1.7 * d.y()) : std::max(std::abs(d.x()), std::abs(d.y()));
      if (r < radii[k]) return CellState::Obstacle;
    }
    return CellState::Free;
  });
  const std::vector<Segment> found = vectorizeGrid(g);
  ASSERT_GT(found.size(), 60u);
  int samples = 0, agree = 0;
  for (const Segment& s : found) {
    EXPECT_GE(s.length(), 0.3);
    const Vec2 n(-s.unitDirection().y(), s.unitDirection().x());
    for (int k = 1; k < 10; ++k) {
      const Vec2 p = s.a + (k / 10.0) * (s.b - s.a);
      auto state = [&](const Vec2& q) {
        return g.at(static_cast<long>(std::floor(q.x() / kRes)), static_cast<long>(std::floor(q.y() / kRes)));
      };
      ++samples;
      agree += state(p + 1.5 * kRes * n) == CellState::Free && state(p - 1.5 * kRes * n) == CellState::Obstacle;
    }
  }
  EXPECT_GE(agree, 0.97 * samples) << agree << " of " << samples;
  expectNoDuplicates(found);
}

TEST(Vectorize, IsDeterministic) {
  const std::vector<Vec2> poly = rotated({{0, 0}, {4.1, 0}, {4.1, 1.8}, {2.4, 1.8}, {2.4, 3.6}, {0, 3.6}},
                                         degToRad(17.0), {2, 1.8});
  const OccupancyGrid g = render({-1.2, -0.8}, 130, 120, room(poly, 0.2));
  const std::vector<Segment> a = vectorizeGrid(g), b = vectorizeGrid(g);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].a, b[i].a);
    EXPECT_EQ(a[i].b, b[i].b);
  }
}

// Options do what they say: min_length drops short walls; a bump one cell deep does not cut a wall at
// the default max_line_distance but does at a tighter one, and one four cells deep always does.
TEST(Vectorize, OptionsChangeTheResult) {
  const std::vector<Vec2> poly = {{0, 0}, {3, 0}, {3, 0.8}, {0, 0.8}};
  OccupancyGrid g = render({-0.5, -0.5}, 80, 40, room(poly, 0.15));
  ASSERT_EQ(g.at(40, 9), CellState::Obstacle);  // the bottom wall's surface is y = 0, under row 10
  ASSERT_EQ(g.at(40, 10), CellState::Free);
  OccupancyGrid bump = g;
  setCell(bump, 40, 10, CellState::Obstacle);
  EXPECT_EQ(vectorizeGrid(bump).size(), 4u) << describe(vectorizeGrid(bump));
  VectorizeOptions tight;
  tight.max_line_distance = 0.4;
  EXPECT_EQ(vectorizeGrid(g, tight).size(), 4u) << describe(vectorizeGrid(g, tight));
  EXPECT_EQ(vectorizeGrid(bump, tight).size(), 5u) << describe(vectorizeGrid(bump, tight));
  OccupancyGrid box = g;
  for (long y = 10; y < 14; ++y) setCell(box, 40, y, CellState::Obstacle);
  EXPECT_EQ(vectorizeGrid(box).size(), 5u) << describe(vectorizeGrid(box));
  VectorizeOptions longer;
  longer.min_length = 1.0;
  EXPECT_EQ(vectorizeGrid(g, longer).size(), 2u) << describe(vectorizeGrid(g, longer));
}

// An office of 10 x 10 rooms of 4 m on a 40 m x 40 m grid at 5 cm (640,000 cells), with doors, a
// slanted wall per room and noise: the vectorizer's time on one thread.
TEST(Vectorize, LargeGridIsFast) {
  const long n = 800;
  OccupancyGrid g = render({-20.0, -20.0}, n, n, [](const Vec2& p) {
    const double lx = std::fmod(p.x() + 20.0, 4.0), ly = std::fmod(p.y() + 20.0, 4.0);
    const bool wall_x = lx < 0.15, wall_y = ly < 0.15;
    const bool door_x = wall_x && ly > 1.5 && ly < 2.4, door_y = wall_y && lx > 2.0 && lx < 2.9;
    if ((wall_x && !door_x) || (wall_y && !door_y)) return CellState::Obstacle;
    // A slanted cabinet in each room.
    const double s = (lx - 1.0) * 0.8 - (ly - 2.6) * 0.6, t = (lx - 1.0) * 0.6 + (ly - 2.6) * 0.8;
    if (std::abs(s) < 0.2 && std::abs(t) < 0.6) return CellState::Obstacle;
    return CellState::Free;
  });
  std::mt19937 rng(3);
  std::uniform_int_distribution<long> cell(0, n - 1);
  for (int k = 0; k < 3000; ++k) setCell(g, cell(rng), cell(rng), CellState::Obstacle);
  for (int k = 0; k < 20000; ++k) setCell(g, cell(rng), cell(rng), CellState::Unknown);

  std::vector<Segment> found = vectorizeGrid(g);  // warm up
  double best_ms = 1e9;
  for (int i = 0; i < 5; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    found = vectorizeGrid(g);
    const auto t1 = std::chrono::steady_clock::now();
    best_ms = std::min(best_ms, std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  std::cout << "[ timing   ] vectorizeGrid(800 x 800 cells): " << best_ms << " ms (best of 5), " << found.size()
            << " segments\n";
  RecordProperty("vectorize_640k_ms", std::to_string(best_ms));
  // Each room has at least its four walls and the cabinet's four sides.
  EXPECT_GT(found.size(), 100u * 8u);
  expectNoDuplicates(found);
#if defined(NDEBUG) && !defined(__SANITIZE_ADDRESS__)
  // The target is well under 100 ms; the bound is loose because the build machine is shared.
  EXPECT_LT(best_ms, 100.0);
#endif
}

}  // namespace
}  // namespace selfloc
