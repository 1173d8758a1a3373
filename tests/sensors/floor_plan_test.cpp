// Floor plan text format and obstacle lists (sensors/sim/floor_plan.h), and the default office plan.
#include "sensors/sim/floor_plan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <string>

#include "engine/error.h"

namespace selfloc::sim {
namespace {

constexpr double kEps = 1e-12;

bool sameSegment(const Segment& s, const Segment& t) {
  return (s.a - t.a).norm() < 1e-9 && (s.b - t.b).norm() < 1e-9;
}

bool contains(const std::vector<Segment>& list, const Segment& s) {
  return std::any_of(list.begin(), list.end(), [&](const Segment& t) { return sameSegment(s, t); });
}

// Parses `text` expecting a ParseError at `line` whose message mentions `fragment`.
void expectParseError(const std::string& text, std::size_t line, const std::string& fragment) {
  SCOPED_TRACE(text);
  try {
    parseFloorPlan(text, "test.plan");
    FAIL() << "no ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), "test.plan");
    EXPECT_EQ(e.line(), line);
    EXPECT_NE(e.message().find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("test.plan:" + std::to_string(line) + ":"), std::string::npos);
  }
}

const char* kGood =
    "# a test plan\n"
    "\n"
    "wall 0 0 4 0\n"
    "   wall 4 0 4 6   # trailing comment\n"
    "\twall +4 6 -0.5 6.25\n"
    "door front 1 0 2 0\n"
    "door back 1 6 2 6\n"
    "box 2 3 0.5 0.25 90\n"
    "waypoint 1 1\n"
    "waypoint 3 5.5\n"
    "# the end\n";

TEST(FloorPlanParse, ReadsEveryStatementKind) {
  const FloorPlan plan = parseFloorPlan(kGood);
  ASSERT_EQ(plan.walls.size(), 3u);
  EXPECT_TRUE(sameSegment(plan.walls[0], {{0, 0}, {4, 0}}));
  EXPECT_TRUE(sameSegment(plan.walls[1], {{4, 0}, {4, 6}}));
  EXPECT_TRUE(sameSegment(plan.walls[2], {{4, 6}, {-0.5, 6.25}}));
  ASSERT_EQ(plan.doors.size(), 2u);
  EXPECT_EQ(plan.doors[0].name, "front");
  EXPECT_TRUE(sameSegment(plan.doors[0].leaf, {{1, 0}, {2, 0}}));
  EXPECT_EQ(plan.doors[1].name, "back");
  ASSERT_EQ(plan.boxes.size(), 1u);
  EXPECT_NEAR(plan.boxes[0].center.x(), 2.0, kEps);
  EXPECT_NEAR(plan.boxes[0].center.y(), 3.0, kEps);
  EXPECT_NEAR(plan.boxes[0].half_w, 0.5, kEps);
  EXPECT_NEAR(plan.boxes[0].half_h, 0.25, kEps);
  EXPECT_NEAR(plan.boxes[0].yaw, std::numbers::pi / 2, kEps);  // degrees in the file, radians inside
  ASSERT_EQ(plan.waypoints.size(), 2u);
  EXPECT_NEAR(plan.waypoints[1].x(), 3.0, kEps);
  EXPECT_NEAR(plan.waypoints[1].y(), 5.5, kEps);
}

TEST(FloorPlanParse, EmptyAndCommentOnlyTextIsAnEmptyPlan) {
  const FloorPlan plan = parseFloorPlan("# nothing\n\n   \n");
  EXPECT_TRUE(plan.walls.empty() && plan.doors.empty() && plan.boxes.empty() && plan.waypoints.empty());
}

TEST(FloorPlanParse, UnknownKeywordNamesItsLine) {
  expectParseError("wall 0 0 1 0\n\nwindow 0 0 1 0\n", 3, "unknown keyword 'window'");
  expectParseError("Wall 0 0 1 0\n", 1, "unknown keyword");  // keywords are case-sensitive
}

TEST(FloorPlanParse, WrongFieldCountNamesItsLine) {
  expectParseError("wall 0 0 1\n", 1, "wall takes 4 fields");
  expectParseError("# c\nwall 0 0 1 0\nwaypoint 1 2 3\n", 3, "waypoint takes 2 fields");
  expectParseError("box 1 1 1 1\n", 1, "box takes 5 fields");
  expectParseError("\n\n\n\ndoor d 0 0 1\n", 5, "door takes 5 fields");
  expectParseError("wall\n", 1, "wall takes 4 fields");
}

TEST(FloorPlanParse, NonNumericValueNamesItsLine) {
  expectParseError("wall 0 0 1 0\nwall 0 0 1.5m 0\n", 2, "not a number: '1.5m'");
  expectParseError("waypoint x 1\n", 1, "not a number: 'x'");
  expectParseError("box 1 1 1 1 ninety\n", 1, "not a number");
  expectParseError("waypoint 1 nan\n", 1, "not finite");
  expectParseError("waypoint inf 1\n", 1, "not finite");
  expectParseError("waypoint + 1\n", 1, "not a number");
}

TEST(FloorPlanParse, BadDoorsAndBoxesNameTheirLine) {
  expectParseError("door a 0 0 1 0\ndoor a 1 0 2 0\n", 2, "duplicate door name 'a'");
  expectParseError("door 0 0 1 0 5\n", 1, "door name must not be a number");
  expectParseError("box 1 1 0 1 0\n", 1, "half sizes must be positive");
  expectParseError("\nbox 1 1 1 -1 0\n", 2, "half sizes must be positive");
}

TEST(FloorPlanParse, ReadFileNamesThePathInErrors) {
  const std::string path = testing::TempDir() + "/floor_plan_test_bad.plan";
  {
    std::ofstream out(path);
    out << "wall 0 0 1 0\nwall 1 0 1 1\nbox 1 1 1\n";
  }
  try {
    readFloorPlan(path);
    FAIL() << "no ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), 3u);
  }
  EXPECT_THROW(readFloorPlan(testing::TempDir() + "/no_such_dir/none.plan"), IoError);
}

TEST(FloorPlanParse, FormatRoundTrips) {
  const FloorPlan plan = parseFloorPlan(kGood);
  const FloorPlan again = parseFloorPlan(formatFloorPlan(plan));
  ASSERT_EQ(again.walls.size(), plan.walls.size());
  for (std::size_t i = 0; i < plan.walls.size(); ++i) {
    EXPECT_EQ(again.walls[i].a, plan.walls[i].a);  // shortest round-trip text: bit-identical
    EXPECT_EQ(again.walls[i].b, plan.walls[i].b);
  }
  ASSERT_EQ(again.doors.size(), plan.doors.size());
  EXPECT_EQ(again.doors[1].name, "back");
  ASSERT_EQ(again.boxes.size(), 1u);
  EXPECT_NEAR(again.boxes[0].yaw, plan.boxes[0].yaw, 1e-15);
  ASSERT_EQ(again.waypoints.size(), plan.waypoints.size());
  EXPECT_EQ(again.waypoints[1], plan.waypoints[1]);
}

TEST(FloorPlanObstacles, BoxSidesAreTheRotatedRectangle) {
  Box box;
  box.center = Vec2(2, 3);
  box.half_w = 0.5;
  box.half_h = 0.25;
  box.yaw = std::numbers::pi / 2;  // the half_w axis points along +y
  const auto sides = boxSides(box);
  ASSERT_EQ(sides.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR((sides[i].b - sides[(i + 1) % 4].a).norm(), 0.0, kEps);
  EXPECT_NEAR(sides[0].a.x(), 2.25, kEps);  // corner (+half_w, -half_h) rotated by 90 degrees
  EXPECT_NEAR(sides[0].a.y(), 3.5, kEps);
  double perimeter = 0;
  for (const auto& s : sides) perimeter += s.length();
  EXPECT_NEAR(perimeter, 3.0, kEps);
}

TEST(FloorPlanObstacles, ClosedDoorsAddTheirLeavesOnly) {
  const FloorPlan plan = parseFloorPlan(kGood);
  const Segment front{{1, 0}, {2, 0}}, back{{1, 6}, {2, 6}};

  const auto open = plan.obstacles({});
  EXPECT_EQ(open.size(), 3u + 4u);  // walls + box sides
  EXPECT_FALSE(contains(open, front));
  EXPECT_FALSE(contains(open, back));
  for (const auto& w : plan.walls) EXPECT_TRUE(contains(open, w));
  for (const auto& s : boxSides(plan.boxes[0])) EXPECT_TRUE(contains(open, s));

  const auto one = plan.obstacles({"back"});
  EXPECT_EQ(one.size(), 3u + 1u + 4u);
  EXPECT_TRUE(contains(one, back));
  EXPECT_FALSE(contains(one, front));

  const auto both = plan.obstacles({"front", "back"});
  EXPECT_EQ(both.size(), 3u + 2u + 4u);
  EXPECT_TRUE(contains(both, front));
  EXPECT_TRUE(contains(both, back));
}

TEST(FloorPlanObstacles, UnknownDoorNameThrows) {
  const FloorPlan plan = parseFloorPlan(kGood);
  EXPECT_THROW(plan.obstacles({"frnot"}), InvalidArgument);
}

TEST(FloorPlanOffice, ParsesAndTheRouteStaysInside) {
  const FloorPlan plan = readFloorPlan(SELFLOC_DATA_DIR "/office.plan");
  ASSERT_FALSE(plan.walls.empty());
  double min_x = INFINITY, min_y = INFINITY, max_x = -INFINITY, max_y = -INFINITY;
  for (const auto& w : plan.walls) {
    for (const Vec2& p : {w.a, w.b}) {
      min_x = std::min(min_x, p.x());
      min_y = std::min(min_y, p.y());
      max_x = std::max(max_x, p.x());
      max_y = std::max(max_y, p.y());
    }
  }
  EXPECT_NEAR(max_x - min_x, 20.0, 2.0);
  EXPECT_NEAR(max_y - min_y, 12.0, 2.0);

  ASSERT_GE(plan.waypoints.size(), 3u);
  for (const auto& p : plan.waypoints) {
    EXPECT_GT(p.x(), min_x);
    EXPECT_LT(p.x(), max_x);
    EXPECT_GT(p.y(), min_y);
    EXPECT_LT(p.y(), max_y);
  }
  // The route is a loop of 60-100 m.
  EXPECT_EQ(plan.waypoints.front(), plan.waypoints.back());
  double length = 0;
  for (std::size_t i = 1; i < plan.waypoints.size(); ++i) {
    length += (plan.waypoints[i] - plan.waypoints[i - 1]).norm();
  }
  EXPECT_GE(length, 60.0);
  EXPECT_LE(length, 100.0);

  EXPECT_GE(plan.doors.size(), 4u);
  EXPECT_GE(plan.boxes.size(), 3u);
  // Not only Manhattan geometry: a wall at 30-45 degrees, and a turned box.
  const bool oblique_wall = std::any_of(plan.walls.begin(), plan.walls.end(), [](const Segment& w) {
    const double o = radToDeg(orientationDifference(w.orientation(), 0.0));
    return o >= 30.0 && o <= 60.0;
  });
  EXPECT_TRUE(oblique_wall);
  EXPECT_TRUE(std::any_of(plan.boxes.begin(), plan.boxes.end(),
                          [](const Box& b) { return std::abs(std::remainder(b.yaw, std::numbers::pi / 2)) > 0.1; }));
}

}  // namespace
}  // namespace selfloc::sim
