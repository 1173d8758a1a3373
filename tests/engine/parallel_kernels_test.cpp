// The parallel kernels at 1, 2, 3 and 8 threads against serial references written here, not the
// kernels themselves in a one-thread arena: the transformation evaluation (section 4), the Gaussian
// summation and the hill climbing of the voting localizer (section 2.4), and the whole localization.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "engine/localization/voting_localizer.h"
#include "engine/matching/candidates.h"
#include "engine/matching/corner.h"
#include "engine/matching/evaluation.h"
#include "engine/matching/matcher.h"
#include "test_maps.h"

namespace selfloc {
namespace {

const int kThreads[] = {1, 2, 3, 8};

// Many candidates: every corner pair of the room onto a moved copy, plus random poses.
std::vector<Candidate> manyCandidates(const std::vector<Segment>& m1, const std::vector<Segment>& m2) {
  std::vector<Candidate> c;
  pairCorners(allCorners(m1, CornerOptions{}), allCorners(m2, CornerOptions{}), 0.5, c);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> xy(-3, 3), th(-3.1, 3.1);
  for (int k = 0; k < 3000; ++k) c.push_back({Pose2(xy(rng), xy(rng), th(rng))});
  return c;
}

// The serial reference: each candidate's measure without the index (every M1 segment against every M2
// segment; the evaluation tests hold it against hand-computed cases), sorted by (measure desc, index).
std::vector<ScoredCandidate> referenceTop(const std::vector<Segment>& m1, const std::vector<Segment>& m2,
                                          const std::vector<Candidate>& c, const MatchTestOptions& test,
                                          std::size_t top) {
  std::vector<ScoredCandidate> all;
  for (std::size_t k = 0; k < c.size(); ++k) all.push_back({measureTransformBruteForce(m1, m2, c[k].T_1_2, test), k});
  std::sort(all.begin(), all.end(), [](const ScoredCandidate& a, const ScoredCandidate& b) {
    return a.measure != b.measure ? a.measure > b.measure : a.index < b.index;
  });
  all.resize(std::min(top, all.size()));
  return all;
}

TEST(ParallelKernels, EvaluationEqualsTheSerialReferenceAtEveryThreadCount) {
  const auto m1 = testing::irregularRoom();
  const auto m2 = testing::transformed(m1, Pose2(1.1, -0.4, 0.7).inverse());
  const auto c = manyCandidates(m1, m2);
  ASSERT_GT(c.size(), 3000u);
  MatcherOptions o;
  const SegmentIndex index(m1, o.test.max_distance);
  const auto ref = referenceTop(m1, m2, c, o.test, 64);
  for (int t : kThreads) {
    o.threads = t;
    const Matcher matcher(o);
    const auto got = matcher.evaluate(index, m2, c, 64);
    ASSERT_EQ(got.size(), ref.size()) << t << " threads";
    for (std::size_t k = 0; k < ref.size(); ++k) {
      EXPECT_NEAR(got[k].measure, ref[k].measure, 1e-9) << t << " threads, rank " << k;
      EXPECT_NEAR(got[k].measure, measureTransformBruteForce(m1, m2, c[got[k].index].T_1_2, o.test), 1e-9);
      // The same candidate at each rank, unless the reference's sums tie it with a neighbour to rounding.
      const bool tied = (k > 0 && std::abs(ref[k - 1].measure - ref[k].measure) < 1e-9) ||
                        (k + 1 < ref.size() && std::abs(ref[k + 1].measure - ref[k].measure) < 1e-9);
      if (!tied) {
        EXPECT_EQ(got[k].index, ref[k].index) << t << " threads, rank " << k;
      }
    }
    if (t > 1) {
      o.threads = 1;
      const auto one = Matcher(o).evaluate(index, m2, c, 64);
      for (std::size_t k = 0; k < one.size(); ++k) {
        EXPECT_EQ(got[k].index, one[k].index) << t << " threads, rank " << k;
        EXPECT_EQ(got[k].measure, one[k].measure) << t << " threads, rank " << k;
      }
    }
  }
}

// Random hypotheses clustered around a few places, as corner matches are.
std::vector<Hypothesis> clusteredHypotheses(std::size_t n) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> which(0, 4);
  std::normal_distribution<double> jitter(0.0, 0.3);
  std::uniform_real_distribution<double> w(0.5, 10.0), anywhere(0.0, 20.0);
  const Vec2 places[] = {{3, 4}, {12.5, 7.2}, {18, 18}, {0.2, 19.7}, {9, 9}};
  std::vector<Hypothesis> h;
  for (std::size_t k = 0; k < n; ++k) {
    const Vec2 p = k % 7 == 0 ? Vec2(anywhere(rng), anywhere(rng)) : places[which(rng)] + Vec2(jitter(rng), jitter(rng));
    h.push_back({Pose2(p.x(), p.y(), 0.0), w(rng)});
  }
  return h;
}

// The naive sum: every hypothesis adds its Gaussian to every cell within the cutoff, in hypothesis
// order (the kernel instead adds per occupied cell in bands).
std::vector<double> naiveSum(const std::vector<Hypothesis>& hyp, const SurfaceGrid& g, const LocalizerOptions& o) {
  std::vector<double> v(static_cast<std::size_t>(g.width * g.height), 0.0);
  for (const Hypothesis& h : hyp) {
    const long c = g.cellOf(h.pose.translation());
    if (c < 0) continue;
    const long cx = c % g.width, cy = c / g.width;
    for (long y = 0; y < g.height; ++y)
      for (long x = 0; x < g.width; ++x) {
        const double d2 = static_cast<double>((x - cx) * (x - cx) + (y - cy) * (y - cy)) * g.cell * g.cell;
        if (d2 <= o.gaussian_cutoff * o.gaussian_cutoff * o.sigma * o.sigma)
          v[static_cast<std::size_t>(y * g.width + x)] += h.weight * std::exp(-d2 / (2 * o.sigma * o.sigma));
      }
  }
  return v;
}

SurfaceGrid testGrid() {
  SurfaceGrid g;
  g.origin = Vec2(-0.5, -0.5);
  g.cell = 0.1;
  g.width = 212;
  g.height = 207;
  return g;
}

TEST(ParallelKernels, GaussianSumEqualsTheNaiveSumAndIsIdenticalAtEveryThreadCount) {
  const auto hyp = clusteredHypotheses(4000);
  const SurfaceGrid g = testGrid();
  const LocalizerOptions o;
  const auto ref = naiveSum(hyp, g, o);
  std::vector<double> first;
  for (int t : kThreads) {
    tbb::task_arena arena(t);
    Surface s;
    arena.execute([&] { s = sumGaussians(hyp, g, o); });
    ASSERT_EQ(s.value.size(), ref.size());
    for (std::size_t k = 0; k < ref.size(); ++k)
      ASSERT_NEAR(s.value[k], ref[k], 1e-9 * std::max(1.0, std::abs(ref[k]))) << t << " threads, cell " << k;
    if (first.empty()) first = s.value;
    EXPECT_EQ(s.value, first) << t << " threads: not bit-identical to 1 thread";
  }
}

// The naive climb: from each hypothesis' cell to the greatest strictly greater neighbour (the kernel's
// neighbour order), then maxima counted and ordered by height desc, cell asc.
std::vector<long> naiveMaxima(const Surface& s, const std::vector<Hypothesis>& hyp) {
  const SurfaceGrid& g = s.grid;
  std::vector<long> ends;
  for (const Hypothesis& h : hyp) {
    long c = g.cellOf(h.pose.translation());
    if (c < 0) continue;
    for (bool moved = true; moved;) {
      moved = false;
      const long cx = c % g.width, cy = c / g.width;
      long best = c;
      for (long dy = -1; dy <= 1; ++dy)
        for (long dx = -1; dx <= 1; ++dx) {
          const long x = cx + dx, y = cy + dy;
          if ((dx == 0 && dy == 0) || x < 0 || y < 0 || x >= g.width || y >= g.height) continue;
          if (s.value[static_cast<std::size_t>(y * g.width + x)] > s.value[static_cast<std::size_t>(best)]) best = y * g.width + x;
        }
      if (best != c) c = best, moved = true;
    }
    ends.push_back(c);
  }
  std::sort(ends.begin(), ends.end());
  ends.erase(std::unique(ends.begin(), ends.end()), ends.end());
  std::sort(ends.begin(), ends.end(), [&](long a, long b) {
    const double va = s.value[static_cast<std::size_t>(a)], vb = s.value[static_cast<std::size_t>(b)];
    return va != vb ? va > vb : a < b;
  });
  return ends;
}

TEST(ParallelKernels, HillClimbingEqualsTheNaiveClimbAtEveryThreadCount) {
  const auto hyp = clusteredHypotheses(3000);
  Surface s;
  {
    tbb::task_arena one(1);
    one.execute([&] { s = sumGaussians(hyp, testGrid(), LocalizerOptions{}); });
  }
  const auto ref = naiveMaxima(s, hyp);
  ASSERT_GE(ref.size(), 5u);
  for (int t : kThreads) {
    tbb::task_arena arena(t);
    std::vector<LocalMaximum> got;
    arena.execute([&] { got = climbToMaxima(s, hyp); });
    ASSERT_EQ(got.size(), ref.size()) << t << " threads";
    for (std::size_t k = 0; k < ref.size(); ++k) EXPECT_EQ(got[k].cell, ref[k]) << t << " threads, maximum " << k;
  }
}

TEST(ParallelKernels, LocalizationIsIdenticalAtEveryThreadCount) {
  const auto map = testing::irregularRoom();
  const Pose2 truth(2.9, 1.3, 0.6);
  const auto part = testing::mapOf(testing::transformed(map, truth.inverse()));
  LocalizationResult first;
  for (int t : kThreads) {
    LocalizerOptions o;
    o.threads = t;
    const VotingLocalizer loc(map, o);
    const LocalizationResult r = loc.localize(part);
    ASSERT_TRUE(r.found);
    EXPECT_LT((r.pose.translation() - truth.translation()).norm(), 0.02) << t << " threads";
    if (t == 1) {
      first = r;
      continue;
    }
    EXPECT_EQ(r.pose.x, first.pose.x) << t;
    EXPECT_EQ(r.pose.y, first.pose.y) << t;
    EXPECT_EQ(r.pose.theta, first.pose.theta) << t;
    EXPECT_EQ(r.score, first.score) << t;
    EXPECT_EQ(r.hypotheses, first.hypotheses) << t;
    EXPECT_EQ(r.maxima, first.maxima) << t;
  }
}

}  // namespace
}  // namespace selfloc
