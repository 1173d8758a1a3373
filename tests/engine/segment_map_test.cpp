#include "engine/mapping/segment_map.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "engine/error.h"

namespace selfloc {
namespace {

// The walls of a room and a little more, directed as seen from inside (counter-clockwise): the
// truth the noisy pieces are cut from.
std::vector<Segment> roomWalls() {
  return {
      {{0, 0}, {10, 0}},       // south wall, seen from the north
      {{10, 0}, {10, 6}},      // east
      {{10, 6}, {0, 6}},       // north
      {{0, 6}, {0, 0}},        // west
      {{3, 2}, {6.5, 4.1}},    // a slanted partition, seen from its left
      {{8.5, 3.5}, {8.5, 1}},  // a cupboard front
  };
}

// Cuts `wall` (at least 2.5 m long) into overlapping pieces 0.5 - 2.5 m long, each starting before
// the previous one ends, `passes` times over (as several scans see a wall), each turned by up to
// +-jitter about its midpoint and with Gaussian noise of `noise` on every end, in x and in y.
std::vector<Segment> noisyPieces(const Segment& wall, int passes, double noise, double jitter, std::mt19937& rng) {
  std::uniform_real_distribution<double> len(0.5, 2.5), advance(0.3, 0.9), turn(-jitter, jitter);
  std::normal_distribution<double> n(0.0, noise);
  const double L = wall.length();
  const Vec2 u = wall.unitDirection();
  std::vector<Segment> out;
  for (int p = 0; p < passes; ++p) {
    for (double t = 0;;) {
      double l = len(rng);
      const bool last = t + l >= L;
      if (last) t = std::max(0.0, L - l), l = L - t;  // the last piece ends at the wall's end, full length
      const Vec2 a = wall.a + t * u, b = wall.a + (t + l) * u;
      const Pose2 spin(0, 0, turn(rng));
      const Vec2 m = 0.5 * (a + b);
      Segment s{m + spin.rotate(a - m), m + spin.rotate(b - m)};
      s.a += Vec2(n(rng), n(rng));
      s.b += Vec2(n(rng), n(rng));
      out.push_back(s);
      if (last) break;
      t += advance(rng) * l;  // the next piece starts inside this one: overlap
    }
  }
  return out;
}

double distanceToLine(const Segment& line, const Vec2& p) {
  const Vec2 u = line.unitDirection();
  return std::abs(u.x() * (p.y() - line.a.y()) - u.y() * (p.x() - line.a.x()));
}

// The output segment nearest (in direction and position) to `wall`.
const Segment* findWall(const std::vector<Segment>& merged, const Segment& wall) {
  const Segment* best = nullptr;
  double best_cost = 1e300;
  for (const Segment& s : merged) {
    if (directionDifference(s.direction(), wall.direction()) > 0.3) continue;
    const double cost = (s.midpoint() - wall.midpoint()).norm();
    if (cost < best_cost) best_cost = cost, best = &s;
  }
  return best;
}

// Bit-for-bit equality of two segment lists (Segment has no operator==).
::testing::AssertionResult sameSegments(const std::vector<Segment>& x, const std::vector<Segment>& y) {
  if (x.size() != y.size()) return ::testing::AssertionFailure() << x.size() << " vs " << y.size() << " segments";
  for (std::size_t k = 0; k < x.size(); ++k)
    if (x[k].a != y[k].a || x[k].b != y[k].b)
      return ::testing::AssertionFailure() << "segment " << k << " differs: " << x[k].a.transpose() << " -> "
                                           << x[k].b.transpose() << " vs " << y[k].a.transpose() << " -> "
                                           << y[k].b.transpose();
  return ::testing::AssertionSuccess();
}

std::vector<Segment> sortedByCoordinates(std::vector<Segment> v) {
  std::sort(v.begin(), v.end(), [](const Segment& x, const Segment& y) {
    return std::tie(x.a.x(), x.a.y(), x.b.x(), x.b.y()) < std::tie(y.a.x(), y.a.y(), y.b.x(), y.b.y());
  });
  return v;
}

TEST(SegmentMap, NoisyOverlappingPiecesMergeBackIntoOneSegmentPerWall) {
  for (unsigned seed : {1u, 2u, 3u, 4u, 5u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    const std::vector<Segment> walls = roomWalls();
    std::vector<Segment> pieces;
    for (const Segment& w : walls) {
      const auto p = noisyPieces(w, 4, 0.01, degToRad(1.0), rng);
      pieces.insert(pieces.end(), p.begin(), p.end());
    }
    std::shuffle(pieces.begin(), pieces.end(), rng);
    const SegmentMergeResult r = mergeSegmentsWithSupport(pieces);
    std::ostringstream listing;
    for (std::size_t k = 0; k < r.segments.size(); ++k)
      listing << r.segments[k].a.transpose() << " -> " << r.segments[k].b.transpose() << " (" << r.support[k]
              << " pieces)\n";
    ASSERT_EQ(r.segments.size(), walls.size()) << pieces.size() << " pieces merged into\n" << listing.str();
    ASSERT_EQ(r.support.size(), r.segments.size());
    EXPECT_EQ(std::accumulate(r.support.begin(), r.support.end(), std::size_t{0}), pieces.size());
    for (const Segment& w : walls) {
      const Segment* m = findWall(r.segments, w);
      ASSERT_NE(m, nullptr);
      EXPECT_LT(radToDeg(directionDifference(m->direction(), w.direction())), 0.5);
      // The merged line within 2 cm of the wall's line along the whole wall...
      EXPECT_LT(distanceToLine(*m, w.a), 0.02);
      EXPECT_LT(distanceToLine(*m, w.b), 0.02);
      // ... and its ends at the wall's ends (the extreme pieces' ends, 1 cm noise each).
      EXPECT_LT((m->a - w.a).norm(), 0.05);
      EXPECT_LT((m->b - w.b).norm(), 0.05);
    }
    EXPECT_GE(r.rounds, 2);  // the last round merged nothing
  }
}

TEST(SegmentMap, TheTwoFacesOfAThinWallStayTwo) {
  std::mt19937 rng(7);
  // A 10 cm partition seen from both sides: opposite directions. Also the degenerate case of both
  // faces on one line (a wall of no thickness): still two surfaces.
  for (double thickness : {0.1, 0.0}) {
    SCOPED_TRACE(thickness);
    const Segment north{{0, 0}, {5, 0}}, south{{5, -thickness}, {0, -thickness}};
    EXPECT_FALSE(segmentsMergeable(north, south));  // the pair test itself, not only the grid's bins
    EXPECT_FALSE(segmentsMergeable(north, {{4, -thickness}, {1, -thickness}}));
    std::vector<Segment> pieces = noisyPieces(north, 3, 0.005, degToRad(0.5), rng);
    const auto back = noisyPieces(south, 3, 0.005, degToRad(0.5), rng);
    pieces.insert(pieces.end(), back.begin(), back.end());
    const auto merged = mergeSegments(pieces);
    ASSERT_EQ(merged.size(), 2u);
    EXPECT_NE(findWall(merged, north), nullptr);
    EXPECT_NE(findWall(merged, south), nullptr);
    EXPECT_NE(findWall(merged, north), findWall(merged, south));
  }
}

TEST(SegmentMap, ParallelWallsThirtyCentimetresApartStayApart) {
  std::mt19937 rng(11);
  // Same direction (a wall and a shelf in front of it, both seen from the room).
  const Segment wall{{0, 0}, {6, 0}}, shelf{{1, 0.3}, {5, 0.3}};
  std::vector<Segment> pieces = noisyPieces(wall, 3, 0.01, degToRad(1.0), rng);
  const auto front = noisyPieces(shelf, 3, 0.01, degToRad(1.0), rng);
  pieces.insert(pieces.end(), front.begin(), front.end());
  const auto merged = mergeSegments(pieces);
  ASSERT_EQ(merged.size(), 2u);
  EXPECT_LT(distanceToLine(*findWall(merged, wall), wall.midpoint()), 0.02);
  EXPECT_LT(distanceToLine(*findWall(merged, shelf), shelf.midpoint()), 0.02);
}

TEST(SegmentMap, CollinearPiecesMergeAcrossSmallGapsOnly) {
  const Segment left{{0, 0}, {2, 0}};
  // A door of 1 m: two walls. Gaps below max_gap (0.2 m) close; above it they do not.
  EXPECT_EQ(mergeSegments({left, {{3, 0}, {5, 0}}}).size(), 2u);
  EXPECT_EQ(mergeSegments({left, {{2.25, 0}, {5, 0}}}).size(), 2u);
  const auto closed = mergeSegments({left, {{2.15, 0}, {5, 0}}});
  ASSERT_EQ(closed.size(), 1u);
  EXPECT_NEAR((closed[0].a - Vec2(0, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((closed[0].b - Vec2(5, 0)).norm(), 0.0, 1e-12);
  // Off the line by more than max_distance (0.08 m): apart, however close along it.
  EXPECT_EQ(mergeSegments({left, {{1, 0.1}, {3, 0.1}}}).size(), 2u);
  EXPECT_EQ(mergeSegments({left, {{1, 0.05}, {3, 0.05}}}).size(), 1u);
  // Turned by more than max_angle (5 degrees): apart.
  const Pose2 turn6(1.5, 0, degToRad(6)), turn4(1.5, 0, degToRad(4));
  EXPECT_EQ(mergeSegments({left, Segment{{-0.2, 0}, {0.2, 0}}.transformed(turn6)}).size(), 2u);
  EXPECT_EQ(mergeSegments({left, Segment{{-0.2, 0}, {0.2, 0}}.transformed(turn4)}).size(), 1u);
}

TEST(SegmentMap, ChainsMergeTransitively) {
  // A and C are 1.2 m apart: not linked, but both are linked to B.
  const Segment A{{0, 0}, {1, 0}}, B{{1.1, 0.02}, {2.1, 0.02}}, C{{2.2, 0}, {3.2, 0}};
  EXPECT_FALSE(segmentsMergeable(A, C));
  EXPECT_TRUE(segmentsMergeable(A, B));
  EXPECT_TRUE(segmentsMergeable(B, C));
  for (const auto& input : {std::vector<Segment>{A, B, C}, {C, A, B}, {B, C, A}}) {
    const SegmentMergeResult r = mergeSegmentsWithSupport(input);
    ASSERT_EQ(r.segments.size(), 1u);
    EXPECT_EQ(r.support[0], 3u);
    EXPECT_NEAR(r.segments[0].a.x(), 0.0, 1e-9);
    EXPECT_NEAR(r.segments[0].b.x(), 3.2, 1e-9);
    EXPECT_GT(r.segments[0].b.x(), r.segments[0].a.x());  // directed like its members
  }
}

TEST(SegmentMap, ALongChainOfPiecesAlongACurveIsNotOneChord) {
  // Pieces of 0.3 m around a half circle of 5 m radius: neighbours turn by 3.4 degrees and are linked,
  // so the chain is one cluster; no single line fits it, and every merged segment must still lie on
  // the curve (within max_distance), not be the 10 m chord.
  const double R = 5.0, step = 0.06;
  std::vector<Segment> pieces;
  for (double t = 0; t + step <= std::numbers::pi + 1e-9; t += step)
    pieces.push_back({{R * std::cos(t), R * std::sin(t)}, {R * std::cos(t + step), R * std::sin(t + step)}});
  ASSERT_TRUE(segmentsMergeable(pieces[0], pieces[1]));
  const auto merged = mergeSegments(pieces);
  EXPECT_GT(merged.size(), 4u);
  EXPECT_LT(merged.size(), pieces.size());
  const SegmentMergeOptions o;
  for (const Segment& s : merged) {
    for (double f = 0; f <= 1.0; f += 0.1) {
      const Vec2 p = s.a + f * (s.b - s.a);
      EXPECT_LT(std::abs(p.norm() - R), o.max_distance + 0.01) << s.a.transpose() << " -> " << s.b.transpose();
    }
  }
}

TEST(SegmentMap, OutputDoesNotDependOnTheInputOrder) {
  std::mt19937 rng(21);
  std::vector<Segment> pieces;
  for (const Segment& w : roomWalls()) {
    const auto p = noisyPieces(w, 3, 0.02, degToRad(2.0), rng);
    pieces.insert(pieces.end(), p.begin(), p.end());
  }
  // Clutter: short segments in every direction, some of which link.
  std::uniform_real_distribution<double> x(0, 10), y(0, 6), a(-3.14, 3.14), l(0.05, 0.6);
  for (int k = 0; k < 300; ++k) {
    const Vec2 c(x(rng), y(rng));
    const double t = a(rng), h = 0.5 * l(rng);
    pieces.push_back({c - h * Vec2(std::cos(t), std::sin(t)), c + h * Vec2(std::cos(t), std::sin(t))});
  }
  const auto reference = mergeSegments(pieces);
  EXPECT_TRUE(sameSegments(mergeSegments(pieces), reference));  // deterministic
  for (int trial = 0; trial < 5; ++trial) {
    std::shuffle(pieces.begin(), pieces.end(), rng);
    const auto merged = mergeSegments(pieces);
    // Up to ordering is what is asked; the canonical order makes the lists equal outright.
    EXPECT_TRUE(sameSegments(sortedByCoordinates(merged), sortedByCoordinates(reference)));
    EXPECT_TRUE(sameSegments(merged, reference));
  }
  // Longest first.
  for (std::size_t k = 1; k < reference.size(); ++k) EXPECT_GE(reference[k - 1].length(), reference[k].length());
}

// The grid finds every linked pair: after one round, the clusters are the connected components of
// the link graph over all pairs (brute force). Lines 12 degrees apart in direction so no component
// spans two lines (a split cluster would differ from the component by design).
TEST(SegmentMap, GridFindsTheSameClustersAsAllPairs) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> pos(-15, 15), len(0.1, 1.2), gap(-0.3, 0.35), jitter(-0.002, 0.002);
  std::vector<Segment> pieces;
  for (int line = 0; line < 30; ++line) {
    const double dir = degToRad(12.0 * line - 180.0 + 1.0);
    const Vec2 u(std::cos(dir), std::sin(dir));
    Vec2 p(pos(rng), pos(rng));
    for (int k = 0; k < 8; ++k) {
      const double l = len(rng);
      pieces.push_back({p + Vec2(jitter(rng), jitter(rng)), p + l * u + Vec2(jitter(rng), jitter(rng))});
      p += (l + gap(rng)) * u;
    }
  }
  std::vector<std::size_t> parent(pieces.size());
  std::iota(parent.begin(), parent.end(), 0);
  const auto find = [&](std::size_t x) {
    while (parent[x] != x) x = parent[x];
    return x;
  };
  for (std::size_t i = 0; i < pieces.size(); ++i)
    for (std::size_t j = i + 1; j < pieces.size(); ++j)
      if (segmentsMergeable(pieces[i], pieces[j])) parent[find(j)] = find(i);
  std::vector<std::size_t> sizes(pieces.size(), 0);
  for (std::size_t i = 0; i < pieces.size(); ++i) ++sizes[find(i)];
  std::vector<std::size_t> expected;
  for (std::size_t s : sizes)
    if (s > 0) expected.push_back(s);
  SegmentMergeOptions one_round;
  one_round.max_rounds = 1;
  std::vector<std::size_t> got = mergeSegmentsWithSupport(pieces, one_round).support;
  std::sort(expected.begin(), expected.end());
  std::sort(got.begin(), got.end());
  EXPECT_EQ(got, expected);
  EXPECT_LT(expected.size(), pieces.size());  // the fixture does merge
}

TEST(SegmentMap, MinSupportDropsSegmentsSeenTooFewTimes) {
  const Segment wall{{0, 0}, {4, 0}}, once{{0, 2}, {1, 2}};
  const std::vector<Segment> input{wall, {{1, 0.01}, {3, 0.01}}, {{2, -0.01}, {4, -0.01}}, once};
  EXPECT_EQ(mergeSegments(input).size(), 2u);
  SegmentMergeOptions o;
  o.min_support = 2;
  const SegmentMergeResult r = mergeSegmentsWithSupport(input, o);
  ASSERT_EQ(r.segments.size(), 1u);
  EXPECT_EQ(r.support[0], 3u);
  EXPECT_NEAR(r.segments[0].a.x(), 0.0, 1e-3);
  EXPECT_NEAR(r.segments[0].b.x(), 4.0, 1e-3);
  o.min_support = 4;
  EXPECT_TRUE(mergeSegments(input, o).empty());
}

TEST(SegmentMap, TheFitIsLengthWeighted) {
  // A 4 m segment on y = 0 and a 1 m one on y = 0.05 overlapping it: the line is at 0.05 / 5 = 0.01
  // (each weighed by its length), not halfway.
  const auto merged = mergeSegments({{{0, 0}, {4, 0}}, {{1.5, 0.05}, {2.5, 0.05}}});
  ASSERT_EQ(merged.size(), 1u);
  EXPECT_NEAR(merged[0].a.y(), 0.01, 1e-9);
  EXPECT_NEAR(merged[0].b.y(), 0.01, 1e-9);
  EXPECT_NEAR(merged[0].a.x(), 0.0, 1e-9);
  EXPECT_NEAR(merged[0].b.x(), 4.0, 1e-9);
}

TEST(SegmentMap, EmptyAndDegenerateInput) {
  const SegmentMergeResult r = mergeSegmentsWithSupport({});
  EXPECT_TRUE(r.segments.empty());
  EXPECT_TRUE(r.support.empty());
  EXPECT_EQ(r.rounds, 0);
  // Points carry no direction: ignored.
  EXPECT_TRUE(mergeSegments({{{1, 1}, {1, 1}}}).empty());
  // One segment comes back unchanged, bit for bit.
  const Segment s{{0.1234567, -2.5}, {3.3, 7.0000001}};
  EXPECT_TRUE(sameSegments(mergeSegments({s}), {s}));
}

TEST(SegmentMap, BadOptionsAndCoordinatesAreInvalidArguments) {
  const std::vector<Segment> one{{{0, 0}, {1, 0}}};
  for (auto bad : {+[](SegmentMergeOptions& o) { o.max_angle = 0; },
                   +[](SegmentMergeOptions& o) { o.max_angle = 2.0; },
                   +[](SegmentMergeOptions& o) { o.max_distance = 0; },
                   +[](SegmentMergeOptions& o) { o.max_distance = NAN; },
                   +[](SegmentMergeOptions& o) { o.max_gap = -0.1; },
                   +[](SegmentMergeOptions& o) { o.min_support = 0; },
                   +[](SegmentMergeOptions& o) { o.max_rounds = 0; }}) {
    SegmentMergeOptions o;
    bad(o);
    EXPECT_THROW(mergeSegments(one, o), InvalidArgument);
  }
  EXPECT_THROW(mergeSegments({{{0, 0}, {NAN, 0}}}), InvalidArgument);
  EXPECT_THROW(mergeSegments({{{0, 0}, {INFINITY, 0}}}), InvalidArgument);
  EXPECT_THROW(mergeSegments({{{0, 0}, {2e9, 0}}}), InvalidArgument);
}

}  // namespace
}  // namespace selfloc
