#include "engine/matching/matcher.h"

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

// A corridor whose walls run past both scans' view (so no segment end is shared and no two walls
// cross) with a few posts along them that the segments leave out, as extraction drops such clutter:
// only the returns fix the position along it. World frame; scan 1 at the origin's `pose1`.
std::vector<Segment> postCorridorWalls() {
  return {{{-10, 0}, {40, 0}}, {{40, 2.5}, {-10, 2.5}}};
}
std::vector<Segment> postCorridorWorld() {
  auto w = postCorridorWalls();
  // Posts of 0.15 m, at irregular places on both sides (walked so their faces are seen from the
  // corridor).
  for (const Vec2& c : {Vec2(2.3, 0.15), Vec2(3.9, 2.35), Vec2(5.6, 0.15), Vec2(7.1, 0.15),
                        Vec2(8.4, 2.35), Vec2(11.0, 2.35), Vec2(12.7, 0.15)}) {
    const double h = 0.075;
    w.push_back({{c.x() - h, c.y() - h}, {c.x() + h, c.y() - h}});
    w.push_back({{c.x() + h, c.y() - h}, {c.x() + h, c.y() + h}});
    w.push_back({{c.x() + h, c.y() + h}, {c.x() - h, c.y() + h}});
    w.push_back({{c.x() - h, c.y() + h}, {c.x() - h, c.y() - h}});
  }
  return w;
}
// The partial map of a scan at `pose` (world): the visible stretch of the two walls as segments (from
// abeam of the sensor to `ahead` metres ahead) and the free space cast among walls and posts.
PartialMap postCorridorView(const Pose2& pose, double ahead = 25) {
  PartialMap m;
  const double x0 = pose.x, x1 = pose.x + ahead;
  m.segments = testing::transformed({{{x0, 0}, {x1, 0}}, {{x1, 2.5}, {x0, 2.5}}}, pose.inverse());
  m.free_space = testing::castFreeSpace(postCorridorWorld(), pose);
  return m;
}

TEST(Generators, RotationHypothesesAreTheDirectionsTheWallsAgreeOn) {
  // One segment pair: exactly its rotation.
  const std::vector<Segment> a = {{{0, 0}, {2 * std::cos(0.3), 2 * std::sin(0.3)}}};
  const std::vector<Segment> b = {{{1, 1}, {1 + std::cos(-0.2), 1 + std::sin(-0.2)}}};
  const auto one = rotationHypotheses(a, b, 0.3, 0, degToRad(2), 4);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_NEAR(one[0], 0.5, 1e-12);
  // A room and its view turned by 2.2 rad: the true rotation leads (its walls all agree on it), the
  // others are at least three bins apart, and no more than asked for come out.
  const Pose2 truth(1.5, 0.8, 2.2);
  const auto r =
      rotationHypotheses(testing::irregularRoom(), partialView(truth), 0.3, 0, degToRad(2), 5);
  ASSERT_EQ(r.size(), 5u);
  EXPECT_NEAR(wrapAngle(r[0] - truth.theta), 0, 1e-9);
  for (std::size_t i = 0; i < r.size(); ++i)
    for (std::size_t j = i + 1; j < r.size(); ++j)
      EXPECT_GE(std::abs(wrapAngle(r[i] - r[j])), 3 * degToRad(2) - degToRad(2.01));
  // Segments shorter than the minimum give nothing.
  EXPECT_TRUE(rotationHypotheses(a, b, 5.0, 0, degToRad(2), 4).empty());
  EXPECT_THROW(rotationHypotheses(a, b, 0.3, 0, 0.0, 4), InvalidArgument);
}

TEST(Generators, AddRotationSkipsOnesWithinABin) {
  std::vector<double> r = {0.5, -3.1};
  addRotation(r, 0.52, 0.035);  // within a bin of 0.5
  addRotation(r, 3.16, 0.035);  // within a bin of -3.1 across the wrap at pi
  ASSERT_EQ(r.size(), 2u);
  addRotation(r, 1.0, 0.035);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[2], 1.0);
  std::vector<double> none;
  addRotation(none, 0.2, 0.035);
  EXPECT_EQ(none, std::vector<double>{0.2});
}

TEST(Generators, PointVotePeaksAtTheTrueTranslation) {
  // Scattered points and the same points seen from a pose (0.7, -1.1, 0.4): at the true rotation
  // the vote peaks within half a cell of the true translation; at another rotation it does not.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-4.0, 4.0);
  std::vector<Vec2> p1;
  for (int k = 0; k < 150; ++k) p1.push_back({u(rng), u(rng)});
  const Pose2 truth(0.7, -1.1, 0.4);
  std::vector<Vec2> p2;
  for (int k = 0; k < 150; k += 2) p2.push_back(truth.inverse().apply(p1[k]));
  PointVoteOptions o;
  std::vector<Candidate> c;
  std::vector<double> votes;
  pointVoteCandidates(p1, p2, {truth.theta, truth.theta + 0.7}, o, c, votes);
  ASSERT_EQ(c.size(), 2 * o.per_rotation);
  ASSERT_EQ(votes.size(), c.size());
  EXPECT_EQ(c[0].corner1, kPointVoteCandidate);
  EXPECT_LT(std::hypot(c[0].T_1_2.x - truth.x, c[0].T_1_2.y - truth.y), 0.5 * o.cell);
  EXPECT_EQ(c[0].T_1_2.theta, truth.theta);
  EXPECT_GE(votes[0], 75.0);  // every point of M2 agrees there
  for (std::size_t k = 1; k < o.per_rotation; ++k) EXPECT_LE(votes[k], votes[k - 1]);
  EXPECT_LT(votes[o.per_rotation], 0.5 * votes[0]);  // the wrong rotation's best peak
  // Peaks of one rotation are apart.
  for (std::size_t i = 0; i < o.per_rotation; ++i)
    for (std::size_t j = i + 1; j < o.per_rotation; ++j)
      EXPECT_GE(std::hypot(c[i].T_1_2.x - c[j].T_1_2.x, c[i].T_1_2.y - c[j].T_1_2.y),
                o.nms_translation - o.cell);
  // Outside the window the truth is not voted on.
  PointVoteOptions small = o;
  small.window = 0.5;
  std::vector<Candidate> cs;
  std::vector<double> vs;
  pointVoteCandidates(p1, p2, {truth.theta}, small, cs, vs);
  for (const auto& x : cs) EXPECT_GT(std::hypot(x.T_1_2.x - truth.x, x.T_1_2.y - truth.y), 0.3);
  small.cell = 0;
  EXPECT_THROW(pointVoteCandidates(p1, p2, {0.0}, small, cs, vs), InvalidArgument);
}

TEST(Matcher, PointVoteFindsACorridorPositionThatOnlyTheReturnsFix) {
  const Pose2 pose1(0, 1.25, 0), pose2(1.1, 1.1, 0.05);
  const Pose2 truth = pose1.inverse() * pose2;
  const PartialMap m1 = postCorridorView(pose1), m2 = postCorridorView(pose2);
  MatcherOptions o;
  o.threads = 1;
  o.point_vote_below = 1e9;  // run it whatever the best score (the gates are tested below)
  const MatchResult r = Matcher(o).match(m1, m2);
  const PoseError e = poseError(truth, r.T_1_2);
  EXPECT_LT(e.trans, 0.03);
  EXPECT_LT(e.rot, degToRad(0.5));
  EXPECT_GT(r.candidates_generated, 0u);
  // Without it, no corner (the walls are parallel), no shared segment end and nothing near the
  // truth to polish from.
  o.point_vote = false;
  const PoseError without = poseError(truth, Matcher(o).match(m1, m2).T_1_2);
  EXPECT_GT(without.trans, 0.15);
}

TEST(Matcher, PointVoteRunsForAmbiguousWinners) {
  // Scan 2 sees its walls 1.5 m less far: its end-on-end candidates slide 1.5 m more than the
  // start-on-start ones, and the two (both wrong) score within 2% of a perfect overlap of each
  // other. With the default gates the ambiguity alone starts the search.
  const Pose2 pose1(0, 1.25, 0), pose2(1.1, 1.1, 0.05);
  const Pose2 truth = pose1.inverse() * pose2;
  const PartialMap m1 = postCorridorView(pose1), m2 = postCorridorView(pose2, 23.5);
  MatcherOptions o;
  o.threads = 1;
  EXPECT_LT(poseError(truth, Matcher(o).match(m1, m2).T_1_2).trans, 0.03);
  o.point_vote_ambiguity = 0;
  // The winner without the vote is 0.40 m from the truth, just within the prior-free polish's
  // reach, which would find the truth from there: held to the segment polish's 0.3 m it cannot.
  o.prior_free_polish_max_shift = o.point_refine_max_shift;
  EXPECT_GT(poseError(truth, Matcher(o).match(m1, m2).T_1_2).trans, 0.15);
}

TEST(Matcher, PointVoteSkipsStrongUnambiguousWinners) {
  // The room seen from two poses, with free space: the corner winner is strong and no other
  // candidate comes close, so the vote stays off unless the gate is raised above any score.
  const auto room = testing::irregularRoom();
  const Pose2 pose1(1.0, 1.0, 0.3), pose2(2.2, 1.4, 0.9);
  PartialMap m1 = testing::mapOf(testing::transformed(room, pose1.inverse()));
  PartialMap m2 = testing::mapOf(testing::transformed(room, pose2.inverse()));
  m1.free_space = testing::castFreeSpace(room, pose1);
  m2.free_space = testing::castFreeSpace(room, pose2);
  MatcherOptions o;
  o.threads = 1;
  o.point_vote = false;
  const MatchResult off = Matcher(o).match(m1, m2);
  o.point_vote = true;
  const MatchResult gated = Matcher(o).match(m1, m2);
  o.point_vote_below = 1e9;
  const MatchResult always = Matcher(o).match(m1, m2);
  EXPECT_EQ(gated.candidates_generated, off.candidates_generated);
  EXPECT_EQ(gated.candidates_refined, off.candidates_refined);
  EXPECT_GT(always.candidates_refined, off.candidates_refined);
  EXPECT_EQ(gated.T_1_2.x, off.T_1_2.x);
  const Pose2 truth = pose1.inverse() * pose2;
  EXPECT_LT(poseError(truth, always.T_1_2).trans, 0.02);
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
  o = {};
  o.point_vote_stride = 0;
  EXPECT_THROW(Matcher{o}, InvalidArgument);
  o = {};
  o.point_vote_search.window = 0;
  EXPECT_THROW(Matcher{o}, InvalidArgument);
  o = {};
  o.point_vote_ambiguity = -1;
  EXPECT_THROW(Matcher{o}, InvalidArgument);
  EXPECT_THROW(Method::parse("fastest"), InvalidArgument);
}

}  // namespace
}  // namespace selfloc
