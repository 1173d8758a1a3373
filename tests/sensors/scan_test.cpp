// LaserScan::point and the CARMEN fan of BENCHMARK.md ("Reading the logs").
#include "sensors/laser/scan.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/error.h"

namespace selfloc::laser {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTol = 1e-12;

TEST(ScanFan, OddCountSpansBothEndsOfTheHalfCircle) {
  for (const std::size_t n : {3u, 181u, 361u}) {
    LaserScan s;
    setCarmenFan(s, n);
    ASSERT_EQ(s.size(), n);
    EXPECT_NEAR(s.angle_min, -kPi / 2, kTol);
    EXPECT_NEAR(s.angle_increment, kPi / static_cast<double>(n - 1), kTol);
    EXPECT_NEAR(s.angle(0), -kPi / 2, kTol) << n;
    EXPECT_NEAR(s.angle((n - 1) / 2), 0.0, kTol) << n;
    EXPECT_NEAR(s.angle(n - 1), kPi / 2, kTol) << n;
  }
}

TEST(ScanFan, EvenCountStopsOneIncrementShortOfPlusHalfPi) {
  for (const std::size_t n : {2u, 180u, 360u}) {
    LaserScan s;
    setCarmenFan(s, n);
    ASSERT_EQ(s.size(), n);
    EXPECT_NEAR(s.angle_min, -kPi / 2, kTol);
    EXPECT_NEAR(s.angle_increment, kPi / static_cast<double>(n), kTol);
    EXPECT_NEAR(s.angle(n / 2), 0.0, kTol) << n;
    EXPECT_NEAR(s.angle(n - 1), kPi / 2 - kPi / static_cast<double>(n), kTol) << n;
  }
}

TEST(ScanFan, MatchesTheBenchmarkFormulaForEveryRay) {
  for (const std::size_t n : {180u, 181u, 360u, 361u}) {
    LaserScan s;
    setCarmenFan(s, n);
    const double step = (n % 2 == 1) ? kPi / static_cast<double>(n - 1) : kPi / static_cast<double>(n);
    for (std::size_t k = 0; k < n; ++k) {
      EXPECT_NEAR(s.angle(k), -kPi / 2 + static_cast<double>(k) * step, 1e-12) << "n=" << n << " k=" << k;
    }
  }
}

TEST(ScanFan, KeepsExistingRangesWhenResizing) {
  LaserScan s;
  s.ranges = {1.0, 2.0, 3.0};
  setCarmenFan(s, 3);
  EXPECT_EQ(s.ranges, (std::vector<double>{1.0, 2.0, 3.0}));
  setCarmenFan(s, 4);
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s.ranges[2], 3.0);
}

TEST(ScanFan, RejectsFewerThanTwoRays) {
  LaserScan s;
  EXPECT_THROW(setCarmenFan(s, 0), InvalidArgument);
  EXPECT_THROW(setCarmenFan(s, 1), InvalidArgument);
}

TEST(ScanPoint, WithoutOffsetIsThePolarPoint) {
  LaserScan s;
  setCarmenFan(s, 181);
  s.ranges.assign(181, 2.0);
  const Vec2 right = s.point(0);  // -pi/2: the robot's right
  EXPECT_NEAR(right.x(), 0.0, kTol);
  EXPECT_NEAR(right.y(), -2.0, kTol);
  const Vec2 ahead = s.point(90);
  EXPECT_NEAR(ahead.x(), 2.0, kTol);
  EXPECT_NEAR(ahead.y(), 0.0, kTol);
  const Vec2 left = s.point(180);
  EXPECT_NEAR(left.x(), 0.0, kTol);
  EXPECT_NEAR(left.y(), 2.0, kTol);
  const Vec2 diag = s.point(45);  // -45 degrees
  EXPECT_NEAR(diag.x(), std::sqrt(2.0), kTol);
  EXPECT_NEAR(diag.y(), -std::sqrt(2.0), kTol);
}

TEST(ScanPoint, FrontLaserOffsetShiftsAlongRobotX) {
  LaserScan s;
  setCarmenFan(s, 180);
  s.ranges.assign(180, 1.5);
  s.laser_offset = Pose2(0.3, 0.0, 0.0);
  const Vec2 ahead = s.point(90);
  EXPECT_NEAR(ahead.x(), 1.8, kTol);
  EXPECT_NEAR(ahead.y(), 0.0, kTol);
  const Vec2 right = s.point(0);
  EXPECT_NEAR(right.x(), 0.3, kTol);
  EXPECT_NEAR(right.y(), -1.5, kTol);
}

TEST(ScanPoint, RotatedOffsetRotatesTheRay) {
  LaserScan s;
  setCarmenFan(s, 3);
  s.ranges = {1.0, 1.0, 1.0};
  s.laser_offset = Pose2(0.1, 0.2, kPi / 2);  // laser looks along the robot's +y
  const Vec2 ahead = s.point(1);
  EXPECT_NEAR(ahead.x(), 0.1, kTol);
  EXPECT_NEAR(ahead.y(), 1.2, kTol);
  const Vec2 laser_right = s.point(0);  // laser -y is robot +x
  EXPECT_NEAR(laser_right.x(), 1.1, kTol);
  EXPECT_NEAR(laser_right.y(), 0.2, kTol);
}

TEST(ScanValid, LimitsAreExclusive) {
  LaserScan s;
  setCarmenFan(s, 4);
  s.range_min = 0.05;
  s.range_max = 40.0;
  s.ranges = {0.05, 0.0500001, 39.9999, 40.0};
  EXPECT_FALSE(s.valid(0));
  EXPECT_TRUE(s.valid(1));
  EXPECT_TRUE(s.valid(2));
  EXPECT_FALSE(s.valid(3));
}

}  // namespace
}  // namespace selfloc::laser
