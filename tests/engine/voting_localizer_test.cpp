#include "engine/localization/voting_localizer.h"

#include <gtest/gtest.h>

#include "engine/error.h"
#include "test_maps.h"

namespace selfloc {
namespace {

constexpr double kPi = std::numbers::pi;

// A floor of three rooms: the irregular room, a second room of another shape beside it, and the
// irregular room's mirror image below (the same corners, other places: the vote must tell them apart).
std::vector<Segment> floorMap() {
  std::vector<Segment> map = testing::irregularRoom();
  const std::vector<Vec2> outline = {{10, 0}, {15, 0}, {15, 1.5}, {16, 1.5}, {16, 4}, {12, 4},
                                     {12, 3}, {10, 3}, {10, 0}};
  for (std::size_t i = 0; i + 1 < outline.size(); ++i) map.push_back({outline[i], outline[i + 1]});
  for (const Segment& s : testing::irregularRoom())  // mirrored in y (and reversed: inside on the left)
    map.push_back({Vec2(s.b.x(), -2 - s.b.y()), Vec2(s.a.x(), -2 - s.a.y())});
  return map;
}

// What a robot at `truth` sees of the irregular room: some of its walls, in the robot's frame.
PartialMap viewFrom(const Pose2& truth, const std::vector<int>& walls) {
  const auto room = testing::irregularRoom();
  std::vector<Segment> part;
  for (int k : walls) part.push_back(room[static_cast<std::size_t>(k)]);
  return testing::mapOf(testing::transformed(part, truth.inverse()));
}

// Views of walls {0, 1, 2, 3, 4, 9, 10} from three poses, each of which `loc` must find exactly;
// `check` then sees the result and every candidate.
template <class Check>
void expectCutOutViewsFoundExactly(const VotingLocalizer& loc, Check&& check) {
  for (const Pose2& truth : {Pose2(1.5, 1.2, 0.4), Pose2(5.0, 3.5, -2.5), Pose2(3.0, 4.0, kPi)}) {
    SCOPED_TRACE(::testing::Message() << "truth " << truth.x << " " << truth.y << " " << truth.theta);
    std::vector<LocalizationCandidate> all;
    const LocalizationResult r = loc.localize(viewFrom(truth, {0, 1, 2, 3, 4, 9, 10}), &all);
    ASSERT_TRUE(r.found);
    const PoseError e = poseError(truth, r.pose);
    EXPECT_LT(e.trans, 1e-6);
    EXPECT_LT(e.rot, 1e-6);
    ASSERT_FALSE(all.empty());
    check(r, all);
  }
}

TEST(VotingLocalizer, FindsACutOutPartialMapExactly) {
  expectCutOutViewsFoundExactly(VotingLocalizer(floorMap()), [](const LocalizationResult& r, const auto& all) {
    EXPECT_GT(r.hypotheses, 0u);
    EXPECT_GT(r.confidence, 0.2) << "the mirrored room must not explain the view as well";
    ASSERT_GE(all.size(), 2u);
    EXPECT_GE(all[0].score, all[1].score);
  });
}

// The paper's decision: the candidate with the greatest eq. 12 vote wins, and on a clean cut-out view
// that is the true pose too.
TEST(VotingLocalizer, TheEq12DecisionFindsACutOutPartialMapExactly) {
  LocalizerOptions o;
  o.decide = LocalizerDecision::SegmentVote;
  expectCutOutViewsFoundExactly(VotingLocalizer(floorMap(), o), [](const LocalizationResult& r, const auto& all) {
    for (const auto& c : all) {
      EXPECT_EQ(c.score, c.segment_vote);
      EXPECT_LE(c.segment_vote, all[0].segment_vote);
    }
    EXPECT_EQ(r.score, all[0].segment_vote);
    EXPECT_GT(r.score, 0.0);
  });
}

// A wall with a parallel one 0.25 m behind it, facing the same way (a double wall, or two copies of
// one wall in a merged map): the wide gates match both, so refining with them first drags a pose that
// starts on the wall halfway to the other one, where the tight gates then match neither. The start
// refined with the tight gates alone stays on the wall, and the field must get to choose it.
TEST(VotingLocalizer, ANearParallelWallDoesNotDragAnExactStart) {
  std::vector<Segment> map = floorMap();
  map.push_back({{0, -0.25}, {6, -0.25}});
  const VotingLocalizer loc(map);
  for (const Pose2& truth : {Pose2(1.5, 1.2, 0.4), Pose2(3.0, 4.0, kPi)}) {
    const LocalizationResult r = loc.localize(viewFrom(truth, {0, 1, 7}));
    ASSERT_TRUE(r.found);
    const PoseError e = poseError(truth, r.pose);
    EXPECT_LT(e.trans, 1e-6) << truth.x << " " << truth.y;
    EXPECT_LT(e.rot, 1e-6);
  }
}

TEST(VotingLocalizer, SymmetricRoomGivesTwoEqualMaxima) {
  // A rectangle is the same room turned by half a turn about its centre: two places explain any
  // view of it equally, and the confidence must say so.
  const std::vector<Segment> rect = {{{-3, -2}, {3, -2}}, {{3, -2}, {3, 2}}, {{3, 2}, {-3, 2}}, {{-3, 2}, {-3, -2}}};
  const VotingLocalizer loc(rect);
  const Pose2 truth(1.0, 0.5, 0.3);
  const Pose2 twin = Pose2(0, 0, kPi) * truth;
  const LocalizationResult r = loc.localize(testing::mapOf(testing::transformed(rect, truth.inverse())));
  ASSERT_TRUE(r.found);
  const double e1 = poseError(truth, r.pose).trans, e2 = poseError(twin, r.pose).trans;
  EXPECT_LT(std::min(e1, e2), 1e-6);
  const Pose2& other = e1 < e2 ? twin : truth;
  EXPECT_LT(poseError(other, r.runner_up).trans, 1e-6);
  EXPECT_NEAR(r.runner_up_score, r.score, 1e-6 * r.score);
  EXPECT_LT(r.confidence, 1e-6);
}

TEST(VotingLocalizer, HypothesesPruneOnlyWhatCannotMatch) {
  const auto map = floorMap();
  const LocalizerOptions o;
  std::vector<Corner> mc = allCorners(map, o.map_corners);
  std::stable_sort(mc.begin(), mc.end(), [](const Corner& a, const Corner& b) { return a.amplitude < b.amplitude; });
  const auto part = viewFrom(Pose2(1.5, 1.2, 0.4), {0, 1, 2, 3, 4, 9, 10});
  const auto pc = allCorners(part.segments, o.partial_corners);
  const auto hyps = cornerHypotheses(mc, pc, o);
  std::size_t expected = 0;
  for (const auto& p : pc)
    for (const auto& m : mc) expected += std::abs(p.amplitude - m.amplitude) <= o.max_amplitude_difference;
  EXPECT_EQ(hyps.size(), expected);
  for (const auto& h : hyps) {
    const double d = radToDeg(std::abs(pc[static_cast<std::size_t>(h.partial_corner)].amplitude -
                                       mc[static_cast<std::size_t>(h.map_corner)].amplitude));
    EXPECT_NEAR(h.weight, 10.0 * std::exp(-d / 180.0), 1e-12);  // eq. 11
  }
}

TEST(VotingLocalizer, GaussianSumMatchesDirectSum) {
  LocalizerOptions o;
  const SurfaceGrid g{Vec2(-1, -1), 0.1, 30, 25};
  const std::vector<Hypothesis> hyps = {{Pose2(0.23, 0.41, 0), 10, 0, 0}, {Pose2(0.5, 0.5, 1), 7, 1, 0},
                                        {Pose2(1.6, 1.2, 2), 4, 2, 1}};
  const Surface s = sumGaussians(hyps, g, o);
  for (long k = 0; k < g.width * g.height; k += 7) {
    const Vec2 c = g.center(k);
    double v = 0;
    for (const auto& h : hyps) {
      // Each Gaussian sits on its hypothesis' cell centre.
      const double d2 = (c - g.center(g.cellOf(h.pose.translation()))).squaredNorm();
      if (d2 <= 9 * o.sigma * o.sigma + 1e-12) v += h.weight * std::exp(-d2 / (2 * o.sigma * o.sigma));
    }
    EXPECT_NEAR(s.value[static_cast<std::size_t>(k)], v, 1e-9) << k;
  }
  const auto maxima = climbToMaxima(s, hyps);
  ASSERT_FALSE(maxima.empty());
  // The two near hypotheses share a hill; the far one has its own.
  EXPECT_EQ(maxima.size(), 2u);
  EXPECT_EQ(maxima[0].members, (std::vector<std::size_t>{0, 1}));
  EXPECT_EQ(maxima[1].members, (std::vector<std::size_t>{2}));
}

TEST(VotingLocalizer, IdenticalAtOneAndTwoThreads) {
  LocalizerOptions o1, o2;
  o1.threads = 1, o2.threads = 2;
  const VotingLocalizer a(floorMap(), o1), b(floorMap(), o2);
  const auto part = viewFrom(Pose2(4.2, 1.1, 1.0), {1, 2, 3, 4, 5, 6, 13});
  std::vector<LocalizationCandidate> ca, cb;
  const auto ra = a.localize(part, &ca), rb = b.localize(part, &cb);
  EXPECT_EQ(ra.pose.x, rb.pose.x);
  EXPECT_EQ(ra.pose.y, rb.pose.y);
  EXPECT_EQ(ra.pose.theta, rb.pose.theta);
  EXPECT_EQ(ra.score, rb.score);
  EXPECT_EQ(ra.runner_up_score, rb.runner_up_score);
  ASSERT_EQ(ca.size(), cb.size());
  for (std::size_t k = 0; k < ca.size(); ++k) EXPECT_EQ(ca[k].score, cb[k].score);
  // The kernels themselves, on many hypotheses.
  std::vector<Corner> mc = a.mapCorners();
  const auto hyps = cornerHypotheses(mc, allCorners(part.segments, o1.partial_corners), o1);
  ASSERT_GT(hyps.size(), 50u);
  tbb::task_arena one(1), two(2);
  Surface s1, s2;
  std::vector<LocalMaximum> m1, m2;
  one.execute([&] { s1 = sumGaussians(hyps, a.grid(), o1); m1 = climbToMaxima(s1, hyps); });
  two.execute([&] { s2 = sumGaussians(hyps, a.grid(), o1); m2 = climbToMaxima(s2, hyps); });
  EXPECT_EQ(s1.value, s2.value);
  ASSERT_EQ(m1.size(), m2.size());
  for (std::size_t k = 0; k < m1.size(); ++k) {
    EXPECT_EQ(m1[k].cell, m2[k].cell);
    EXPECT_EQ(m1[k].members, m2[k].members);
  }
}

// The screening (a few samples first, all of them only for starts near the best) is a shortcut: it
// must not change the answer.
TEST(VotingLocalizer, ScreeningDoesNotChangeTheWinner) {
  LocalizerOptions fast, full;
  full.screen_samples = 0;  // every start scored on every coarse sample
  const VotingLocalizer a(floorMap(), fast), b(floorMap(), full);
  for (const Pose2& truth : {Pose2(1.5, 1.2, 0.4), Pose2(5.0, 3.5, -2.5), Pose2(6.8, 2.6, 1.9)}) {
    const auto part = viewFrom(truth, {0, 1, 2, 3, 4, 5, 6, 7, 12, 13});
    const auto ra = a.localize(part), rb = b.localize(part);
    EXPECT_EQ(ra.pose.x, rb.pose.x);
    EXPECT_EQ(ra.pose.y, rb.pose.y);
    EXPECT_EQ(ra.pose.theta, rb.pose.theta);
    EXPECT_LT(poseError(truth, ra.pose).trans, 1e-6);
  }
}

TEST(VotingLocalizer, BadInputIsAClearError) {
  const VotingLocalizer loc(floorMap());
  EXPECT_THROW(loc.localize(PartialMap{}), InvalidArgument);
  // Parallel walls never meet: no corner, nothing to vote with.
  const std::vector<Segment> corridor = {{{0, 0}, {10, 0}}, {{10, 2}, {0, 2}}};
  EXPECT_THROW(VotingLocalizer{corridor}, InvalidArgument);
  EXPECT_THROW(VotingLocalizer{std::vector<Segment>{}}, InvalidArgument);
  const std::vector<Segment> nan = {{{0, 0}, {std::nan(""), 0}}, {{0, 0}, {0, 1}}};
  EXPECT_THROW(VotingLocalizer{nan}, InvalidArgument);
  LocalizerOptions bad;
  bad.sigma = 0;
  EXPECT_THROW((VotingLocalizer{floorMap(), bad}), InvalidArgument);
  // A partial map whose corners match nothing is "not found", not a crash.
  const std::vector<Segment> line = {{{0, 0}, {1, 0}}};
  const auto r = loc.localize(testing::mapOf(line));
  EXPECT_FALSE(r.found);
}

}  // namespace
}  // namespace selfloc
