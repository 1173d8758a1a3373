#include "engine/matcher.h"

#include <gtest/gtest.h>

#include <random>

#include "test_maps.h"

namespace selfloc {
namespace {

constexpr double kPi = std::numbers::pi;

// M2: part of the room (what a robot sees from one side), in the frame of a robot at `truth`.
std::vector<Segment> partialView(const Pose2& truth) {
  auto room = testing::irregularRoom();
  std::vector<Segment> part(room.begin(), room.begin() + 6);
  part.push_back(room[9]);
  part.push_back(room[10]);
  part.push_back(room[13]);
  return testing::transformed(part, truth.inverse());
}

bool containsTransform(const std::vector<Candidate>& c, const Pose2& T) {
  for (const auto& x : c)
    if (std::hypot(x.T_1_2.x - T.x, x.T_1_2.y - T.y) < 1e-9 &&
        std::abs(wrapAngle(x.T_1_2.theta - T.theta)) < 1e-9)
      return true;
  return false;
}

TEST(Generators, EachProducesTheTrueTransform) {
  const auto m1 = testing::irregularRoom();
  const Pose2 truth(1.5, 0.8, 2.2);
  const auto m2 = partialView(truth);
  const CornerOptions co;
  const GeneratorOptions go;
  {
    std::vector<Candidate> c;
    pairCorners(successiveCorners(m1, co), successiveCorners(m2, co),
                go.amplitude_tolerance, c);
    EXPECT_TRUE(containsTransform(c, truth)) << "successive";
  }
  {
    std::vector<Candidate> c;
    pairCorners(perpendicularGeneratorCorners(m1, co, go), perpendicularGeneratorCorners(m2, co, go),
                go.amplitude_tolerance, c);
    EXPECT_TRUE(containsTransform(c, truth)) << "perpendicular";
  }
  {
    std::vector<Candidate> c;
    pairCorners(allCorners(m1, co), allCorners(m2, co), go.amplitude_tolerance, c);
    EXPECT_TRUE(containsTransform(c, truth)) << "all";
  }
  {
    std::mt19937 rng(1);
    std::vector<Candidate> c;
    pairCorners(randomGeneratorCorners(m1, m1.size(), co, go, rng),
                randomGeneratorCorners(m2, m2.size(), co, go, rng), go.amplitude_tolerance, c);
    EXPECT_TRUE(containsTransform(c, truth)) << "random";
  }
}

// A corridor with a door in its lower wall: every wall is parallel to the others, so no two segments
// form a corner; the door's frame (the segment ends at x = 4 and x = 5) fixes the position along it.
std::vector<Segment> corridorWithDoor() {
  return {{{0, 0}, {4, 0}}, {{5, 0}, {12, 0}}, {{12, 2}, {0, 2}}};
}
// What a robot at `truth` sees of it: a shorter stretch, in its own frame.
std::vector<Segment> corridorView(const Pose2& truth) {
  return testing::transformed({{{1, 0}, {4, 0}}, {{5, 0}, {10, 0}}, {{10, 2}, {1.5, 2}}}, truth.inverse());
}

TEST(Generators, SegmentEndsProduceTheTrueTransformInACorridor) {
  const auto m1 = corridorWithDoor();
  const Pose2 truth(1.2, 0.3, 0.25);
  const auto m2 = corridorView(truth);
  EXPECT_TRUE(allCorners(m1, CornerOptions{}).empty());
  std::vector<Candidate> c;
  pairSegmentEnds(m1, m2, 0.3, 0, c);
  EXPECT_EQ(c.size(), 2u * 3u * 3u);
  EXPECT_TRUE(containsTransform(c, truth));
  for (const auto& x : c) EXPECT_EQ(x.corner1, kSegmentEndCandidate);
  // Only the longest segment of each map: the door frame's ends are lost, the far ends remain.
  std::vector<Candidate> longest;
  pairSegmentEnds(m1, m2, 0.3, 1, longest);
  EXPECT_EQ(longest.size(), 2u);
  // Segments shorter than the minimum give no candidate.
  std::vector<Candidate> none;
  pairSegmentEnds(m1, m2, 20.0, 0, none);
  EXPECT_TRUE(none.empty());
}

TEST(Generators, HistogramFindsPrincipalAndNormalDirections) {
  const auto room = testing::irregularRoom();
  const OrientationHistogram h = orientationHistogram(room, 36);
  // Walls along x dominate (6 + 1.5 + 3.5 + 3 + ... metres): principal bucket 0, normal bucket 18.
  EXPECT_EQ(h.principal, 0);
  EXPECT_EQ(h.normal(), 18);
}

class MatcherMethods : public ::testing::TestWithParam<std::string> {};

TEST_P(MatcherMethods, RecoversAKnownTransformExactly) {
  MatcherOptions o;
  o.method = Method::parse(GetParam());
  const Matcher matcher(o);
  const auto m1 = testing::mapOf(testing::irregularRoom());
  for (const Pose2& truth : {Pose2(1.5, 0.8, 2.2), Pose2(-0.4, 2.0, -0.3), Pose2(3, 3, kPi)}) {
    const auto m2 = testing::mapOf(partialView(truth));
    const MatchResult r = matcher.match(m1, m2);
    ASSERT_TRUE(r.found);
    EXPECT_NEAR(r.T_1_2.x, truth.x, 1e-6) << GetParam();
    EXPECT_NEAR(r.T_1_2.y, truth.y, 1e-6) << GetParam();
    EXPECT_NEAR(wrapAngle(r.T_1_2.theta - truth.theta), 0, 1e-7) << GetParam();
    EXPECT_NEAR(r.measure_fraction, 1.0, 1e-6);
    EXPECT_GT(r.candidates_evaluated, 0u);
  }
}

INSTANTIATE_TEST_SUITE_P(All, MatcherMethods,
                         ::testing::Values("successive", "random", "perpendicular", "all",
                                           "successive+perpendicular"));

// Clutter: random polylines turning by multiples of 45 degrees, so that there are many corners, many
// candidates and many equal measures (ties the reduction must break the same way at every thread count).
std::vector<Segment> clutter(std::mt19937& rng, int chains) {
  std::uniform_real_distribution<double> u(0, 8), l(0.3, 2.0);
  std::uniform_int_distribution<int> turn(1, 6);
  std::vector<Segment> s;
  for (int c = 0; c < chains; ++c) {
    Vec2 p(u(rng), u(rng));
    double th = 0;
    for (int k = 0; k < 5; ++k) {
      th += turn(rng) * kPi / 4;
      const Vec2 q = p + l(rng) * Vec2(std::cos(th), std::sin(th));
      s.push_back({p, q});
      p = q;
    }
  }
  return s;
}

TEST(Matcher, SameResultAtOneAndTwoThreads) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 5; ++trial) {
    const auto s1 = clutter(rng, 12);
    auto s2 = testing::transformed(std::vector<Segment>(s1.begin(), s1.begin() + 40),
                                   Pose2(0.5, -0.3, 0.7).inverse());
    const auto extra = clutter(rng, 3);
    s2.insert(s2.end(), extra.begin(), extra.end());
    MatcherOptions o1, o2;
    o1.threads = 1;
    o2.threads = 2;
    // Corners only where chains meet: enough candidates for ties, few enough for a unit test.
    o1.corners.vertex_tolerance = o2.corners.vertex_tolerance = 0.5;
    const Matcher a(o1), b(o2);
    const MatchResult ra = a.match(testing::mapOf(s1), testing::mapOf(s2));
    const MatchResult rb = b.match(testing::mapOf(s1), testing::mapOf(s2));
    EXPECT_GT(ra.candidates_evaluated, 500u);
    EXPECT_EQ(ra.T_1_2.x, rb.T_1_2.x);
    EXPECT_EQ(ra.T_1_2.y, rb.T_1_2.y);
    EXPECT_EQ(ra.T_1_2.theta, rb.T_1_2.theta);
    EXPECT_EQ(ra.measure, rb.measure);

    // The kernel itself: the parallel top list equals the serial one, element for element.
    const SegmentIndex index(s1, 0.25);
    std::vector<Candidate> c;
    pairCorners(allCorners(s1, o1.corners), allCorners(s2, o1.corners), 0.17, c);
    const auto serial = evaluateSerial(index, s2, c, {}, 32);
    const auto parallel = b.evaluate(index, s2, c, 32);
    ASSERT_EQ(serial.size(), parallel.size());
    for (std::size_t k = 0; k < serial.size(); ++k) {
      EXPECT_EQ(serial[k].index, parallel[k].index);
      EXPECT_EQ(serial[k].measure, parallel[k].measure);
    }
  }
}

TEST(Matcher, FindsACorridorPositionWithoutCornersOrPrior) {
  const auto m1 = testing::mapOf(corridorWithDoor());
  const Pose2 truth(1.2, 0.3, 0.25);
  const auto m2 = testing::mapOf(corridorView(truth));
  const MatchResult r = Matcher().match(m1, m2);
  ASSERT_TRUE(r.found);
  EXPECT_NEAR(r.T_1_2.x, truth.x, 1e-6);
  EXPECT_NEAR(r.T_1_2.y, truth.y, 1e-6);
  EXPECT_NEAR(wrapAngle(r.T_1_2.theta - truth.theta), 0, 1e-7);
  EXPECT_EQ(r.corners1, 0u);
  // Corners alone have nothing to offer here.
  MatcherOptions o;
  o.segment_ends = false;
  EXPECT_FALSE(Matcher(o).match(m1, m2).found);
}

TEST(Matcher, ScreeningKeepsTheTrueTransform) {
  // Enough segments and candidates for the screening on M2's longest segments to run.
  std::mt19937 rng(3);
  const auto room = testing::irregularRoom();
  const Pose2 truth(1.5, 0.8, 2.2);
  auto s2 = partialView(truth);
  const auto extra = testing::transformed(clutter(rng, 2), truth.inverse());
  s2.insert(s2.end(), extra.begin(), extra.end());
  MatcherOptions o;
  o.prefilter_segments = 4;
  o.prefilter_keep = 16;
  const MatchResult r = Matcher(o).match(testing::mapOf(room), testing::mapOf(s2));
  ASSERT_GT(r.candidates_evaluated, o.prefilter_keep);
  EXPECT_NEAR(r.T_1_2.x, truth.x, 1e-6);
  EXPECT_NEAR(r.T_1_2.y, truth.y, 1e-6);
  EXPECT_NEAR(wrapAngle(r.T_1_2.theta - truth.theta), 0, 1e-7);
}

TEST(Matcher, PriorGatesTheCandidates) {
  const auto m1 = testing::mapOf(testing::irregularRoom());
  const Pose2 truth(1.5, 0.8, 2.2);
  const auto m2 = testing::mapOf(partialView(truth));
  const Matcher matcher;
  const MatchResult free = matcher.match(m1, m2);
  const MatchResult gated = matcher.match(m1, m2, Prior{Pose2(0.2, -0.1, 0.1) * truth});
  EXPECT_LT(gated.candidates_evaluated, free.candidates_evaluated);
  EXPECT_NEAR(gated.T_1_2.x, truth.x, 1e-6);
  EXPECT_NEAR(gated.T_1_2.y, truth.y, 1e-6);
}

TEST(Matcher, EmptyMapsGiveNoMatch) {
  const Matcher matcher;
  const MatchResult r = matcher.match(PartialMap{}, testing::mapOf(testing::irregularRoom()));
  EXPECT_FALSE(r.found);
  EXPECT_EQ(r.candidates_evaluated, 0u);
}

TEST(Matcher, RejectsBadOptions) {
  MatcherOptions o;
  o.threads = -1;
  EXPECT_THROW(Matcher{o}, InvalidArgument);
  o = {};
  o.point_conflict_stride = 0;
  EXPECT_THROW(Matcher{o}, InvalidArgument);
  o = {};
  o.refine_min_eigen_ratio = 1.5;
  EXPECT_THROW(Matcher{o}, InvalidArgument);
  o = {};
  o.point_score_distance = 0;
  EXPECT_THROW(Matcher{o}, InvalidArgument);
  EXPECT_THROW(Method::parse("fastest"), InvalidArgument);
}

}  // namespace
}  // namespace selfloc
