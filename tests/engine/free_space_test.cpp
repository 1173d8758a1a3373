#include "engine/geometry/free_space.h"

#include <gtest/gtest.h>

namespace selfloc {
namespace {

constexpr double kPi = std::numbers::pi;

// A sensor at (1, 0) facing +y that saw a wall 4 m away on every ray but one (unknown).
FreeSpace wallAhead() {
  FreeSpace f;
  f.sensor = Pose2(1, 0, kPi / 2);
  f.angle_min = -kPi / 2;
  f.angle_increment = kPi / 180;
  f.range.assign(181, 0.0f);
  for (int k = 0; k <= 180; ++k) {
    const double a = f.angle_min + k * f.angle_increment;
    f.range[k] = static_cast<float>(std::abs(4.0 / std::cos(a)) > 30 ? 0 : std::abs(4.0 / std::cos(a)));
  }
  f.range[120] = 0.0f;  // no return: says nothing
  return f;
}

TEST(FreeSpace, InsideOnlyWellBeforeTheReturn) {
  const FreeSpace f = wallAhead();
  EXPECT_TRUE(f.contains({1, 2}, 0.3));     // straight ahead, 2 m of the 4 m seen free
  EXPECT_FALSE(f.contains({1, 3.8}, 0.3));  // within the margin of the wall
  EXPECT_FALSE(f.contains({1, 5}, 0.3));    // behind the wall: unseen
  EXPECT_FALSE(f.contains({1, -1}, 0.3));   // behind the sensor: outside the fan
  // Ray 120 (30 degrees left of ahead, in the sensor frame) and its neighbours never count.
  const double a = -kPi / 2 + 120 * kPi / 180;
  const Vec2 q(2.0 * std::cos(a), 2.0 * std::sin(a));
  EXPECT_FALSE(f.contains(f.sensor.apply(q), 0.3));
}

TEST(FreeSpace, ConflictIsTheLengthInsideTheFreeSpace) {
  const FreeSpace f = wallAhead();
  // A 1 m segment across the free space 2 m ahead, and the same moved onto the wall.
  const std::vector<Segment> s = {{{0.5, 2.0}, {1.5, 2.0}}};
  EXPECT_NEAR(freeSpaceConflict(f, s, Pose2(), 0.3, 0.1), 1.0, 1e-9);
  EXPECT_NEAR(freeSpaceConflict(f, s, Pose2(0, 2.0, 0), 0.3, 0.1), 0.0, 1e-9);
  EXPECT_EQ(freeSpaceConflict(FreeSpace{}, s, Pose2(), 0.3, 0.1), 0.0);
}

TEST(FreeSpace, PointConflictCountsReturnsInsideTheOtherFreeSpace) {
  const FreeSpace f = wallAhead();
  // A second scan whose returns all lie on one ray, 1 m from its sensor: 10 rays, one without return.
  FreeSpace g;
  g.angle_min = 0.0;
  g.angle_increment = 0.0;  // every ray along the sensor's x axis
  g.range.assign(10, 1.0f);
  g.range[3] = 0.0f;
  // g's sensor 1 m ahead of f's, facing the same way: its returns sit 2 m ahead of f's sensor, inside
  // f's free space; moved 2.9 m further they sit within the margin of f's wall.
  g.sensor = Pose2(1, 1, kPi / 2);
  EXPECT_EQ(pointConflict(f, g, Pose2(), 0.3, 1), 9u);
  EXPECT_EQ(pointConflict(f, g, Pose2(), 0.3, 2), 5u);  // rays 0, 2, 4, 6, 8
  EXPECT_EQ(pointConflict(f, g, Pose2(0, 1.9, 0), 0.3, 1), 0u);
  EXPECT_EQ(pointConflict(FreeSpace{}, g, Pose2(), 0.3, 1), 0u);
}

}  // namespace
}  // namespace selfloc
