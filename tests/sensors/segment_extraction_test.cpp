// Segment extraction (paper section 4: scan -> partial map) on scans ray-cast here against known walls,
// so every expected end point and direction is exact.
#include "sensors/laser/segment_extraction.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <vector>

#include "engine/error.h"
#include "sensors/laser/carmen_log.h"

namespace selfloc::laser {
namespace {

constexpr double kPi = std::numbers::pi;

// A scan with, for every ray, the index of the wall it hit (-1: nothing, or the ray was made invalid).
struct Cast {
  LaserScan scan;
  std::vector<int> hit;
};

// The 180 degree CARMEN fan of BENCHMARK.md, set here so the tests do not depend on scan.cpp.
void setFan(LaserScan& scan, std::size_t n) {
  scan.angle_min = -kPi / 2;
  scan.angle_increment = n % 2 == 1 ? kPi / static_cast<double>(n - 1) : kPi / static_cast<double>(n);
  scan.ranges.assign(n, 0.0);
}

double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// Ray-casts the fan already set in `scan` from `laser_pose` (world frame) against `walls`, with Gaussian
// range noise of `sigma` metres. Rays that hit nothing read range_max + 10, a max-range sentinel.
Cast cast(const std::vector<Segment>& walls, const Pose2& laser_pose, LaserScan scan, double sigma = 0.0,
          unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma > 0 ? sigma : 1.0);
  Cast c;
  c.hit.assign(scan.size(), -1);
  const Vec2 o = laser_pose.translation();
  for (std::size_t k = 0; k < scan.size(); ++k) {
    const double a = laser_pose.theta + scan.angle(k);
    const Vec2 u(std::cos(a), std::sin(a));
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t w = 0; w < walls.size(); ++w) {
      const Vec2 e = walls[w].b - walls[w].a;
      const double denom = cross(u, e);
      if (std::abs(denom) < 1e-12) continue;
      const Vec2 d = walls[w].a - o;
      const double t = cross(d, e) / denom;  // along the ray
      const double s = cross(d, u) / denom;  // along the wall
      if (t > 1e-9 && s >= -1e-12 && s <= 1.0 + 1e-12 && t < best) {
        best = t;
        c.hit[k] = static_cast<int>(w);
      }
    }
    const double n = sigma > 0 ? noise(rng) : 0.0;
    scan.ranges[k] = std::isfinite(best) && best < scan.range_max ? best + n : scan.range_max + 10.0;
    if (!(best < scan.range_max)) c.hit[k] = -1;
  }
  c.scan = std::move(scan);
  return c;
}

Cast castFan(const std::vector<Segment>& walls, const Pose2& pose, std::size_t rays, double sigma = 0.0,
             unsigned seed = 1) {
  LaserScan scan;
  setFan(scan, rays);
  return cast(walls, pose, scan, sigma, seed);
}

// The rectangle [x0, x1] x [y0, y1] as four walls, counter-clockwise from the bottom.
std::vector<Segment> room(double x0, double y0, double x1, double y1) {
  return {{{x0, y0}, {x1, y0}}, {{x1, y0}, {x1, y1}}, {{x1, y1}, {x0, y1}}, {{x0, y1}, {x0, y0}}};
}

// What a perfect extractor returns for a noise-free cast, in the robot frame: one segment per maximal
// run of rays on the same wall; an end is the wall's corner when the neighbouring ray hit the adjacent
// wall sharing that corner, otherwise the extreme hit point.
struct Expected {
  Segment segment;
  std::size_t first_ray = 0, last_ray = 0;
};

std::vector<Expected> expectedSegments(const Cast& c, const std::vector<Segment>& walls, const Pose2& pose) {
  const Pose2 to_robot = pose.inverse();
  const std::size_t n = c.scan.size();
  auto hitPoint = [&](std::size_t k) {
    const double a = c.scan.angle(k);
    return Vec2(c.scan.ranges[k] * std::cos(a), c.scan.ranges[k] * std::sin(a));
  };
  auto sharedCorner = [&](int w1, int w2) -> std::optional<Vec2> {
    for (const Vec2& p : {walls[w1].a, walls[w1].b})
      for (const Vec2& q : {walls[w2].a, walls[w2].b})
        if ((p - q).norm() < 1e-9) return to_robot.apply(p);
    return std::nullopt;
  };
  std::vector<Expected> out;
  for (std::size_t k = 0; k < n;) {
    if (c.hit[k] < 0) {
      ++k;
      continue;
    }
    std::size_t e = k;
    while (e + 1 < n && c.hit[e + 1] == c.hit[k]) ++e;
    Expected x;
    x.first_ray = k;
    x.last_ray = e;
    x.segment = {hitPoint(k), hitPoint(e)};
    if (k > 0 && c.hit[k - 1] >= 0)
      if (auto corner = sharedCorner(c.hit[k - 1], c.hit[k])) x.segment.a = *corner;
    if (e + 1 < n && c.hit[e + 1] >= 0)
      if (auto corner = sharedCorner(c.hit[e], c.hit[e + 1])) x.segment.b = *corner;
    out.push_back(x);
    k = e + 1;
  }
  return out;
}

double directionErrorDeg(const Segment& got, const Segment& want) {
  return radToDeg(std::abs(wrapAngle(got.direction() - want.direction())));
}

// Distance of p from the infinite line through s.
double lineDistance(const Vec2& p, const Segment& s) {
  return std::abs(cross(s.unitDirection(), p - s.a));
}

void expectMatches(const std::vector<ScanSegment>& got, const std::vector<Expected>& want, double tol_m,
                   double tol_deg) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    SCOPED_TRACE("segment " + std::to_string(i));
    EXPECT_LT((got[i].segment.a - want[i].segment.a).norm(), tol_m);
    EXPECT_LT((got[i].segment.b - want[i].segment.b).norm(), tol_m);
    EXPECT_LT(directionErrorDeg(got[i].segment, want[i].segment), tol_deg);
  }
}

const std::vector<Segment> kRoom = room(-1.5, -2.5, 4.5, 2.5);
const std::vector<Pose2> kRoomPoses = {{0.5, 0.0, 0.0}, {1.2, -0.7, 0.5}, {2.5, 1.0, -1.9}, {3.2, -1.0, 2.3}};

TEST(SegmentExtraction, RoomNoiseFreeEndPointsOnCornersBelowOneMillimetre) {
  for (std::size_t rays : {361u, 180u}) {
    for (const Pose2& pose : kRoomPoses) {
      SCOPED_TRACE("rays " + std::to_string(rays) + " pose " + std::to_string(pose.x) + "," +
                   std::to_string(pose.y) + "," + std::to_string(pose.theta));
      const Cast c = castFan(kRoom, pose, rays);
      const auto want = expectedSegments(c, kRoom, pose);
      ASSERT_GE(want.size(), 2u);
      for (const auto& w : want) ASSERT_GT(w.segment.length(), 0.5) << "fixture: every visible wall is long";
      const auto got = extractScanSegments(c.scan);
      expectMatches(got, want, 1e-3, 0.01);
      for (std::size_t i = 0; i < got.size(); ++i) {
        EXPECT_EQ(got[i].first_ray, want[i].first_ray);
        EXPECT_EQ(got[i].last_ray, want[i].last_ray);
        EXPECT_EQ(got[i].points, want[i].last_ray - want[i].first_ray + 1);
        EXPECT_LT(got[i].rms, 1e-6);
      }
    }
  }
}

TEST(SegmentExtraction, RoomWithCentimetreNoiseWithinThreeCentimetresAndHalfDegree) {
  double worst_m = 0.0, worst_deg = 0.0;
  for (std::size_t rays : {361u, 180u}) {
    for (const Pose2& pose : kRoomPoses) {
      const auto want = expectedSegments(castFan(kRoom, pose, rays), kRoom, pose);
      for (unsigned seed = 1; seed <= 10; ++seed) {
        SCOPED_TRACE("rays " + std::to_string(rays) + " seed " + std::to_string(seed));
        // The defaults keep segments down to 0.15 m / 3 points (clutter matters on real logs); with
        // 1 cm noise such options also keep short fragments at corners, so this accuracy test of the
        // walls themselves asks for walls only.
        SegmentExtractionOptions walls;
        walls.min_points = 5;
        walls.min_length = 0.3;
        const auto got = extractScanSegments(castFan(kRoom, pose, rays, 0.01, seed).scan, walls);
        expectMatches(got, want, 0.03, 0.5);
        for (std::size_t i = 0; i < std::min(got.size(), want.size()); ++i) {
          worst_m = std::max({worst_m, (got[i].segment.a - want[i].segment.a).norm(),
                              (got[i].segment.b - want[i].segment.b).norm()});
          worst_deg = std::max(worst_deg, directionErrorDeg(got[i].segment, want[i].segment));
        }
      }
    }
  }
  RecordProperty("worst_end_point_error_cm", std::to_string(100 * worst_m));
  RecordProperty("worst_direction_error_deg", std::to_string(worst_deg));
}

TEST(SegmentExtraction, RmsAndPointCountReflectTheNoise) {
  const std::vector<Segment> wall = {{{3.0, -4.0}, {3.0, 4.0}}};
  const auto got = extractScanSegments(castFan(wall, {}, 361, 0.01, 7).scan);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_GT(got[0].rms, 0.007);
  EXPECT_LT(got[0].rms, 0.013);
  EXPECT_GE(got[0].points, 200u);
  EXPECT_LE(got[0].points, got[0].last_ray - got[0].first_ray + 1);
}

// Two walls meeting at (3, 1), a corner between two rays.
const std::vector<Segment> kLCorner = {{{3.0, -3.0}, {3.0, 1.0}}, {{3.0, 1.0}, {-1.0, 1.0}}};

TEST(SegmentExtraction, LCornerSplitsExactlyAtTheCorner) {
  for (std::size_t rays : {361u, 180u}) {
    const Cast c = castFan(kLCorner, {}, rays);
    const auto last_on_first = static_cast<std::size_t>(
        std::find(c.hit.begin(), c.hit.end(), 1) - c.hit.begin()) - 1;
    const auto got = extractScanSegments(c.scan);
    ASSERT_EQ(got.size(), 2u);
    EXPECT_EQ(got[0].last_ray, last_on_first);
    EXPECT_EQ(got[1].first_ray, last_on_first + 1);
    EXPECT_LT((got[0].segment.b - Vec2(3.0, 1.0)).norm(), 1e-6);
    EXPECT_LT((got[1].segment.a - Vec2(3.0, 1.0)).norm(), 1e-6);
  }
}

TEST(SegmentExtraction, NoisyLCornerSplitsWithinOneRayAndCornerWithinTwoCentimetres) {
  for (std::size_t rays : {361u, 180u}) {
    const Cast clean = castFan(kLCorner, {}, rays);
    const auto last_on_first = static_cast<std::size_t>(
        std::find(clean.hit.begin(), clean.hit.end(), 1) - clean.hit.begin()) - 1;
    for (unsigned seed = 1; seed <= 20; ++seed) {
      SCOPED_TRACE("rays " + std::to_string(rays) + " seed " + std::to_string(seed));
      const auto got = extractScanSegments(castFan(kLCorner, {}, rays, 0.01, seed).scan);
      ASSERT_EQ(got.size(), 2u);
      EXPECT_LE(std::abs(static_cast<double>(got[0].last_ray) - static_cast<double>(last_on_first)), 1.0);
      EXPECT_EQ(got[1].first_ray, got[0].last_ray + 1);
      EXPECT_LT((got[0].segment.b - Vec2(3.0, 1.0)).norm(), 0.02);
      EXPECT_LT((got[1].segment.a - got[0].segment.b).norm(), 1e-9);  // snapped onto one corner
      EXPECT_LT(orientationDifference(got[0].segment.orientation(), kPi / 2), degToRad(0.5));
      EXPECT_LT(orientationDifference(got[1].segment.orientation(), 0.0), degToRad(0.5));
    }
  }
}

TEST(SegmentExtraction, ShallowCornerOfTwentyDegreesStillSplitsAtTheCorner) {
  // A wall that bends by 20 degrees at (4, 0): too little for a sloppy split to notice where.
  const Vec2 corner(4.0, 0.0);
  const Vec2 end(4.0 - 4.0 * std::sin(degToRad(20)), 4.0 * std::cos(degToRad(20)));
  const std::vector<Segment> walls = {{{4.0, -4.0}, corner}, {corner, end}};
  const Cast c = castFan(walls, {}, 361);
  const auto got = extractScanSegments(c.scan);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_LT((got[0].segment.b - corner).norm(), 1e-6);
  EXPECT_LT(directionErrorDeg(got[1].segment, {corner, end}), 1e-4);
}

TEST(SegmentExtraction, WithoutSnappingEndPointsAreTheExtremePointsProjected) {
  SegmentExtractionOptions opt;
  opt.corner_snap_distance = -1.0;
  const Cast c = castFan(kLCorner, {}, 361);
  const auto got = extractScanSegments(c.scan, opt);
  ASSERT_EQ(got.size(), 2u);
  auto point = [&](std::size_t k) {
    return Vec2(c.scan.ranges[k] * std::cos(c.scan.angle(k)), c.scan.ranges[k] * std::sin(c.scan.angle(k)));
  };
  EXPECT_LT((got[0].segment.a - point(got[0].first_ray)).norm(), 1e-9);
  EXPECT_LT((got[0].segment.b - point(got[0].last_ray)).norm(), 1e-9);
  EXPECT_LT((got[1].segment.a - point(got[1].first_ray)).norm(), 1e-9);
  EXPECT_GT((got[0].segment.b - Vec2(3.0, 1.0)).norm(), 1e-4);  // a ray spacing short of the corner
}

TEST(SegmentExtraction, GapOfInvalidRaysBreaksAWallIntoTwo) {
  const std::vector<Segment> wall = {{{3.0, -4.0}, {3.0, 4.0}}};
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (double bad : {0.0, 0.01, 50.0, inf, nan, -1.0}) {
    SCOPED_TRACE("invalid range " + std::to_string(bad));
    Cast c = castFan(wall, {}, 361);
    for (std::size_t k = 175; k <= 185; ++k) c.scan.ranges[k] = bad;
    const auto got = extractScanSegments(c.scan);
    ASSERT_EQ(got.size(), 2u);
    EXPECT_EQ(got[0].last_ray, 174u);
    EXPECT_EQ(got[1].first_ray, 186u);
    for (const auto& s : got) {
      EXPECT_LT(std::abs(s.segment.a.x() - 3.0), 1e-9);
      EXPECT_LT(std::abs(s.segment.b.x() - 3.0), 1e-9);
    }
  }
  // A single invalid ray is a gap too.
  Cast c = castFan(wall, {}, 361);
  c.scan.ranges[180] = 0.0;
  EXPECT_EQ(extractScanSegments(c.scan).size(), 2u);
}

// A wall at x = 4 with a box face at x = 2 in front of it, seen from the origin.
const std::vector<Segment> kBoxInFront = {{{4.0, -4.0}, {4.0, 4.0}}, {{2.0, -0.5}, {2.0, 0.5}}};

TEST(SegmentExtraction, DepthDiscontinuityGivesSeparateSegmentsAndNoBridge) {
  for (std::size_t rays : {361u, 180u}) {
    for (double sigma : {0.0, 0.01}) {
      SCOPED_TRACE("rays " + std::to_string(rays) + " sigma " + std::to_string(sigma));
      const Cast c = castFan(kBoxInFront, {}, rays, sigma, 3);
      const auto got = extractScanSegments(c.scan);
      ASSERT_EQ(got.size(), 3u);
      for (const auto& s : got) {
        // Every ray a segment covers hit one and the same obstacle.
        for (std::size_t k = s.first_ray; k <= s.last_ray; ++k) EXPECT_EQ(c.hit[k], c.hit[s.first_ray]);
      }
      EXPECT_EQ(c.hit[got[0].first_ray], 0);
      EXPECT_EQ(c.hit[got[1].first_ray], 1);
      EXPECT_EQ(c.hit[got[2].first_ray], 0);
      // The box face ends at its extreme rays (no corner there to snap to).
      const auto want = expectedSegments(castFan(kBoxInFront, {}, rays), kBoxInFront, {});
      expectMatches(got, want, sigma > 0 ? 0.03 : 1e-6, sigma > 0 ? 0.5 : 1e-4);
    }
  }
}

TEST(SegmentExtraction, OcclusionEdgeInsideOneRunGetsNoPhantomCorner) {
  // A face at y = 0.6 ending at x = 3 hides the wall x = 4 beyond it; the lines cross at (4, 0.6), a
  // corner nobody saw. A huge break distance keeps wall and face in one run, so only the split step and
  // the corner test stand between them.
  const std::vector<Segment> walls = {{{4.0, -4.0}, {4.0, 4.0}}, {{3.0, 0.6}, {1.0, 0.6}}};
  SegmentExtractionOptions opt;
  opt.break_distance = 5.0;
  for (std::size_t rays : {361u, 180u}) {
    SCOPED_TRACE("rays " + std::to_string(rays));
    const Cast c = castFan(walls, {}, rays);
    const auto got = extractScanSegments(c.scan, opt);
    const auto want = expectedSegments(c, walls, {});
    ASSERT_EQ(want.size(), 3u);  // wall, face, wall
    expectMatches(got, want, 1e-6, 1e-4);
    EXPECT_GT((got[0].segment.b - Vec2(4.0, 0.6)).norm(), 0.1);
    EXPECT_GT((got[1].segment.a - Vec2(4.0, 0.6)).norm(), 0.9);
  }
}

TEST(SegmentExtraction, MixedReturnAtADepthEdgeDoesNotBendTheWall) {
  // The ray just past the box edge reads a range between box and wall: half-way (an isolated point),
  // 15 cm short of the wall (split off) or 4 cm short (too close to split: dropped as an end outlier).
  for (double short_of_wall : {1.0, 0.15, 0.04}) {
    SCOPED_TRACE("short of wall " + std::to_string(short_of_wall));
    Cast c = castFan(kBoxInFront, {}, 361);
    const auto first_wall_after_box = static_cast<std::size_t>(
        std::find(c.hit.rbegin(), c.hit.rend(), 1).base() - c.hit.begin());
    ASSERT_EQ(c.hit[first_wall_after_box], 0);
    c.scan.ranges[first_wall_after_box] -= short_of_wall;
    const auto got = extractScanSegments(c.scan);
    ASSERT_EQ(got.size(), 3u);
    const Segment& wall = got[2].segment;
    EXPECT_GT(got[2].first_ray, first_wall_after_box);
    EXPECT_LT(lineDistance({4.0, 1.0}, wall), 1e-6);
    EXPECT_LT(lineDistance({4.0, 4.0}, wall), 1e-6);
    EXPECT_LT(orientationDifference(wall.orientation(), kPi / 2), degToRad(0.01));
  }
}

TEST(SegmentExtraction, MinPointsAndMinLengthFilterShortClutter) {
  // A 10 cm stub well in front of the wall: a few rays of clutter.
  std::vector<Segment> walls = {{{4.0, -4.0}, {4.0, 4.0}}, {{1.5, -0.05}, {1.5, 0.05}}};
  const Cast c = castFan(walls, {}, 361);
  const auto stub_rays = std::count(c.hit.begin(), c.hit.end(), 1);
  ASSERT_GE(stub_rays, 5);  // enough points: min_length alone must drop it
  auto hasStub = [&](const std::vector<ScanSegment>& segs) {
    return std::any_of(segs.begin(), segs.end(), [&](const ScanSegment& s) { return c.hit[s.first_ray] == 1; });
  };
  EXPECT_FALSE(hasStub(extractScanSegments(c.scan)));
  SegmentExtractionOptions opt;
  opt.min_length = 0.05;
  EXPECT_TRUE(hasStub(extractScanSegments(c.scan, opt)));
  opt.min_points = static_cast<std::size_t>(stub_rays) + 1;
  EXPECT_FALSE(hasStub(extractScanSegments(c.scan, opt)));
  for (const auto& s : extractScanSegments(c.scan, opt)) {
    EXPECT_GE(s.points, opt.min_points);
    EXPECT_GE(s.segment.length(), opt.min_length);
  }
}

TEST(SegmentExtraction, SegmentsComeOutInScanOrder) {
  // A cluttered scene: room, two boxes, a pillar.
  std::vector<Segment> walls = room(-3.0, -3.0, 5.0, 4.0);
  for (const auto& s : room(1.5, -1.0, 2.2, -0.4)) walls.push_back(s);
  for (const auto& s : room(2.5, 1.0, 3.1, 2.0)) walls.push_back(s);
  walls.push_back({{0.5, 1.5}, {0.9, 1.9}});
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const Pose2 pose(-1.0, 0.2, 0.3 * seed);
    const auto got = extractScanSegments(castFan(walls, pose, 361, 0.01, seed).scan);
    ASSERT_GE(got.size(), 4u);
    for (std::size_t i = 0; i < got.size(); ++i) {
      EXPECT_LE(got[i].first_ray, got[i].last_ray);
      if (i > 0) {
        EXPECT_GT(got[i].first_ray, got[i - 1].last_ray);
      }
    }
  }
}

TEST(SegmentExtraction, EmptyAllInvalidAndTinyScansGiveNoSegments) {
  LaserScan empty;
  EXPECT_TRUE(extractScanSegments(empty).empty());
  EXPECT_TRUE(extractPartialMap(empty).segments.empty());
  LaserScan scan;
  setFan(scan, 361);
  for (double bad : {0.0, 100.0, std::numeric_limits<double>::quiet_NaN()}) {
    std::fill(scan.ranges.begin(), scan.ranges.end(), bad);
    EXPECT_TRUE(extractScanSegments(scan).empty());
  }
  scan.ranges[100] = 2.0;  // one valid ray
  EXPECT_TRUE(extractScanSegments(scan).empty());
}

TEST(SegmentExtraction, LaserOffsetMovesTheSegments) {
  const Pose2 robot(0.8, -0.3, 0.4);
  const Pose2 offset(0.25, -0.1, 0.3);
  for (double sigma : {0.0, 0.01}) {
    Cast c = castFan(kRoom, robot * offset, 361, sigma, 5);
    const auto in_laser_frame = extractScanSegments(c.scan);
    c.scan.laser_offset = offset;
    const auto in_robot_frame = extractScanSegments(c.scan);
    ASSERT_EQ(in_robot_frame.size(), in_laser_frame.size());
    ASSERT_GE(in_robot_frame.size(), 2u);
    for (std::size_t i = 0; i < in_robot_frame.size(); ++i) {
      EXPECT_EQ(in_robot_frame[i].first_ray, in_laser_frame[i].first_ray);
      EXPECT_EQ(in_robot_frame[i].last_ray, in_laser_frame[i].last_ray);
      EXPECT_LT((in_robot_frame[i].segment.a - offset.apply(in_laser_frame[i].segment.a)).norm(), 1e-9);
      EXPECT_LT((in_robot_frame[i].segment.b - offset.apply(in_laser_frame[i].segment.b)).norm(), 1e-9);
      if (sigma == 0.0) {
        // And placed by the robot pose they lie on the room's walls.
        const Segment world = in_robot_frame[i].segment.transformed(robot);
        const double d = std::min({lineDistance(world.a, kRoom[0]) + lineDistance(world.b, kRoom[0]),
                                   lineDistance(world.a, kRoom[1]) + lineDistance(world.b, kRoom[1]),
                                   lineDistance(world.a, kRoom[2]) + lineDistance(world.b, kRoom[2]),
                                   lineDistance(world.a, kRoom[3]) + lineDistance(world.b, kRoom[3])});
        EXPECT_LT(d, 1e-6);
      }
    }
  }
}

TEST(SegmentExtraction, EndPointsAgreeWithLaserScanPoint) {
  // The extractor computes ray end points itself (a cos/sin recurrence); they must be LaserScan::point.
  SegmentExtractionOptions opt;
  opt.corner_snap_distance = -1.0;  // end points are then the first and last points projected
  Cast c = castFan(kRoom, kRoomPoses[1], 361, 0.01, 4);
  c.scan.laser_offset = Pose2(0.12, 0.03, -0.2);
  const auto got = extractScanSegments(c.scan, opt);
  ASSERT_GE(got.size(), 2u);
  for (const auto& s : got) {
    EXPECT_LT(lineDistance(s.segment.a, {s.segment.a, s.segment.b}), 1e-12);
    const Vec2 u = s.segment.unitDirection();
    const Vec2 first = c.scan.point(s.first_ray), last = c.scan.point(s.last_ray);
    // Projection moves a point only across the line, never along it.
    EXPECT_LT(std::abs(u.dot(first - s.segment.a)), 1e-9);
    EXPECT_LT(std::abs(u.dot(last - s.segment.b)), 1e-9);
    EXPECT_LT(lineDistance(first, s.segment), 0.05);
  }
}

TEST(SegmentExtraction, PartialMapHoldsTheSegmentsAndTheStamp) {
  Cast c = castFan(kRoom, kRoomPoses[1], 361, 0.01, 2);
  c.scan.stamp = 1234.5;
  const auto segs = extractScanSegments(c.scan);
  const PartialMap map = extractPartialMap(c.scan);
  EXPECT_EQ(map.stamp, 1234.5);
  ASSERT_EQ(map.segments.size(), segs.size());
  for (std::size_t i = 0; i < segs.size(); ++i) {
    EXPECT_EQ(map.segments[i].a, segs[i].segment.a);
    EXPECT_EQ(map.segments[i].b, segs[i].segment.b);
  }
  EXPECT_EQ(map.origin.x, 0.0);
  EXPECT_EQ(map.origin.theta, 0.0);
}

TEST(SegmentExtraction, RegularPolygonOfHundredSidesInAFullTurnScan) {
  // Many corners and a long scan (20000 rays over 360 degrees): every side found, every corner exact.
  constexpr int kSides = 100;
  constexpr double kRadius = 6.0;
  std::vector<Segment> walls;
  auto vertex = [&](int i) {
    const double a = 2 * kPi * (i + 0.5) / kSides;
    return Vec2(kRadius * std::cos(a), kRadius * std::sin(a));
  };
  for (int i = 0; i < kSides; ++i) walls.push_back({vertex(i), vertex(i + 1)});
  LaserScan scan;
  scan.angle_min = -kPi;
  scan.angle_increment = 2 * kPi / 20000;
  scan.ranges.assign(20000, 0.0);
  const Cast c = cast(walls, {}, scan);
  SegmentExtractionOptions opt;
  opt.split_distance = 0.002;  // the polygon bends by 3.6 degrees per side
  opt.split_distance_per_metre = 0.0;
  opt.merge_angle = degToRad(1.0);
  opt.min_length = 0.1;  // keeps the two halves (19 cm) of the side cut by the scan's start and end
  const auto got = extractScanSegments(c.scan, opt);
  const auto want = expectedSegments(c, walls, {});
  ASSERT_EQ(want.size(), kSides + 1u);  // the side behind the robot is cut by the scan's start and end
  expectMatches(got, want, 1e-6, 1e-4);
}

TEST(SegmentExtraction, GarbageRangesNeverBreakTheInvariants) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> range(-1.0, 45.0);
  std::uniform_int_distribution<int> kind(0, 9);
  const SegmentExtractionOptions opt;
  for (int trial = 0; trial < 200; ++trial) {
    LaserScan scan;
    setFan(scan, trial % 2 ? 361 : 180);
    double r = 3.0;
    for (double& x : scan.ranges) {
      switch (kind(rng)) {
        case 0: x = std::numeric_limits<double>::quiet_NaN(); break;
        case 1: x = std::numeric_limits<double>::infinity(); break;
        case 2: x = range(rng); r = x; break;
        default: x = r += 0.01 * (range(rng) - 22.0) / 22.0; break;  // smooth surfaces in between
      }
    }
    const auto got = extractScanSegments(scan, opt);
    for (std::size_t i = 0; i < got.size(); ++i) {
      const auto& s = got[i];
      EXPECT_TRUE(s.segment.a.allFinite() && s.segment.b.allFinite());
      EXPECT_GE(s.points, opt.min_points);
      EXPECT_GE(s.segment.length(), opt.min_length - 1e-9);
      EXPECT_LE(s.first_ray, s.last_ray);
      EXPECT_LE(s.points, s.last_ray - s.first_ray + 1);
      if (i > 0) {
        EXPECT_GT(s.first_ray, got[i - 1].last_ray);
      }
    }
  }
}

// Real data (Radish intel, 180 rays over 180 degrees): each scan j is paired with the first later scan
// 1 m away as in the pairs-1m protocol, its segments placed into scan i's frame by the reference poses;
// lines that reappear must agree to about a degree and two centimetres. Measured: 49% of the segments of
// 0.5 m or more reappear, median 0.7 deg and 1.8 cm.
TEST(SegmentExtraction, IntelLogSegmentsReappearAcrossScansAtTheReferencePoses) {
  const std::string path = SELFLOC_DATASETS_DIR "/intel-corrected.log.gz";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "dataset not found: " << path;
  const CarmenLog log = readCarmenLog(path);
  std::vector<std::vector<ScanSegment>> segs;
  std::size_t total = 0;
  for (const LogScan& s : log.scans) {
    segs.push_back(extractScanSegments(s.scan));
    total += segs.back().size();
  }
  EXPECT_GT(static_cast<double>(total) / static_cast<double>(log.scans.size()), 4.0);
  std::vector<double> angle_deg, offset_m;
  std::size_t tried = 0;
  for (std::size_t i = 0; i < log.scans.size(); ++i) {
    std::size_t j = i + 1;
    while (j < log.scans.size() && j - i <= 50 &&
           (log.scans[j].pose.translation() - log.scans[i].pose.translation()).norm() < 1.0)
      ++j;
    if (j >= log.scans.size() || j - i > 50) continue;
    const Pose2 T = relativePose(log.scans[i].pose, log.scans[j].pose);
    for (const auto& sj : segs[j]) {
      if (sj.segment.length() < 0.5) continue;
      ++tried;
      const Segment m = sj.segment.transformed(T);
      double best = 0.2, best_angle = 0.0;
      for (const auto& si : segs[i]) {
        const Segment& q = si.segment;
        const double angle = orientationDifference(m.orientation(), q.orientation());
        if (q.length() < 0.5 || angle > degToRad(10)) continue;
        const Vec2 u = q.unitDirection();
        const double t0 = u.dot(m.a - q.a), t1 = u.dot(m.b - q.a);
        if (std::max(t0, t1) < 0.0 || std::min(t0, t1) > q.length()) continue;  // no overlap
        const double d = lineDistance(m.midpoint(), q);
        if (d < best) {
          best = d;
          best_angle = angle;
        }
      }
      if (best < 0.2) {
        offset_m.push_back(best);
        angle_deg.push_back(radToDeg(best_angle));
      }
    }
  }
  ASSERT_GT(tried, 1000u);
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  EXPECT_GT(static_cast<double>(angle_deg.size()) / static_cast<double>(tried), 0.40);
  EXPECT_LT(median(angle_deg), 1.0);
  EXPECT_LT(median(offset_m), 0.025);
  RecordProperty("reappearing_percent", std::to_string(100.0 * static_cast<double>(angle_deg.size()) /
                                                       static_cast<double>(tried)));
  RecordProperty("median_angle_deg", std::to_string(median(angle_deg)));
  RecordProperty("median_offset_cm", std::to_string(100.0 * median(offset_m)));
}

TEST(SegmentExtraction, RejectsOptionsAndScansOutsideTheirDomain) {
  LaserScan scan;
  setFan(scan, 181);
  std::fill(scan.ranges.begin(), scan.ranges.end(), 2.0);
  SegmentExtractionOptions opt;
  EXPECT_NO_THROW(opt.validate());
  opt.split_distance = -0.01;
  EXPECT_THROW(extractScanSegments(scan, opt), InvalidArgument);
  opt = {};
  opt.merge_angle = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(opt.validate(), InvalidArgument);
  opt = {};
  opt.min_length = std::numeric_limits<double>::infinity();
  EXPECT_THROW(opt.validate(), InvalidArgument);
  scan.angle_increment = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(extractScanSegments(scan), InvalidArgument);
}

}  // namespace
}  // namespace selfloc::laser
