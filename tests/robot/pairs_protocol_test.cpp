// Protocol P1 (pairs-1m, ../shared/BENCHMARK.md): median, the pair rule, the noisy prior's draws, the
// summary figures, the JSON report and a short run on data/office.log. Only behaviour is asserted, never
// accuracy (the matcher is being tuned).
#include "robot/protocols/pairs_protocol.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "engine/error.h"

namespace selfloc::test {

// Defined in report_json_test.cpp (same executable).
std::string jsonError(const std::string& text, std::vector<std::string>* top_keys = nullptr,
                      std::vector<std::string>* strings = nullptr);
int pythonJsonCheck(const std::string& text);

namespace {

const std::string kOfficeLog = std::string(SELFLOC_DATA_DIR) + "/office.log";

// A log whose scans sit at the given (x, y) reference positions (heading 0) and carry no rays: enough
// for pairsOf, and for runPairs when there is no pair.
laser::CarmenLog logAt(const std::vector<std::pair<double, double>>& xy, const std::string& path = "test.log") {
  laser::CarmenLog log;
  log.path = path;
  for (std::size_t k = 0; k < xy.size(); ++k) {
    laser::LogScan s;
    s.pose = Pose2(xy[k].first, xy[k].second, 0.0);
    s.odom = s.pose;
    s.stamp = static_cast<double>(k);
    s.line = k + 1;
    log.scans.push_back(s);
  }
  return log;
}

using Pairs = std::vector<std::pair<std::size_t, std::size_t>>;

// ---------------------------------------------------------------------------------------------------
// median

TEST(PairsMedian, OddCountIsTheMiddleValue) {
  EXPECT_DOUBLE_EQ(median({3.0, 1.0, 2.0}), 2.0);
  EXPECT_DOUBLE_EQ(median({7.0}), 7.0);
  EXPECT_DOUBLE_EQ(median({5.0, -1.0, 9.0, 0.0, 2.0}), 2.0);
}

TEST(PairsMedian, EvenCountIsTheMeanOfTheTwoMiddleValues) {
  EXPECT_DOUBLE_EQ(median({4.0, 1.0, 3.0, 2.0}), 2.5);
  EXPECT_DOUBLE_EQ(median({1.0, 2.0}), 1.5);
  EXPECT_DOUBLE_EQ(median({10.0, -10.0}), 0.0);
}

TEST(PairsMedian, EmptyIsZero) { EXPECT_DOUBLE_EQ(median({}), 0.0); }

TEST(PairsMedian, UnsortedWithDuplicates) {
  EXPECT_DOUBLE_EQ(median({5.0, 5.0, 1.0, 9.0, 5.0, 0.0}), 5.0);   // 0 1 5 5 5 9
  EXPECT_DOUBLE_EQ(median({9.0, 8.0, 7.0, 6.0, 5.0, 4.0}), 6.5);   // descending
  EXPECT_DOUBLE_EQ(median({2.0, 2.0, 2.0, 2.0}), 2.0);
  // Against a sort-based reference on a shuffled list.
  std::vector<double> v;
  for (int k = 0; k < 101; ++k) v.push_back(std::fmod(k * 37.0, 101.0) * 0.5);
  EXPECT_DOUBLE_EQ(median(v), 25.0);
  v.push_back(1000.0);  // 102 values: the middle two of 0, 0.5, .., 50, 1000 are 25 and 25.5
  EXPECT_DOUBLE_EQ(median(v), 25.25);
}

// ---------------------------------------------------------------------------------------------------
// Priors

TEST(PairsPrior, ParseAndName) {
  EXPECT_EQ(parsePriorKind("none"), PriorKind::None);
  EXPECT_EQ(parsePriorKind("noisy"), PriorKind::Noisy);
  EXPECT_EQ(priorKindName(PriorKind::None), "none");
  EXPECT_EQ(priorKindName(PriorKind::Noisy), "noisy");
  EXPECT_THROW(parsePriorKind("bogus"), InvalidArgument);
  EXPECT_THROW(parsePriorKind(""), InvalidArgument);
  EXPECT_THROW(parsePriorKind("Noisy"), InvalidArgument);
}

// ---------------------------------------------------------------------------------------------------
// pairsOf

TEST(PairsOf, FirstLaterScanAtLeastSpacingAway) {
  // Positions 0, 0.25, 0.5, 1.0, 1.5, 2.5 on x (exact in binary, so ">= 1.0" is tested at equality).
  const auto log = logAt({{0, 0}, {0.25, 0}, {0.5, 0}, {1.0, 0}, {1.5, 0}, {2.5, 0}});
  EXPECT_EQ(pairsOf(log, 1.0, 50), (Pairs{{0, 3}, {1, 4}, {2, 4}, {3, 5}, {4, 5}}));
  // A larger spacing: 0 -> 1.5 (j 4), 0.25 -> 2.5, 0.5 -> 2.5, 1.0 -> 2.5; 1.5 and 2.5 have none.
  EXPECT_EQ(pairsOf(log, 1.5, 50), (Pairs{{0, 4}, {1, 5}, {2, 5}, {3, 5}}));
}

TEST(PairsOf, MaxGapIsRespected) {
  const auto log = logAt({{0, 0}, {0.25, 0}, {0.5, 0}, {1.0, 0}, {1.5, 0}, {2.5, 0}});
  // j - i <= 2: 0 -> 3 and 1 -> 4 are 3 apart, so 0 and 1 have no pair.
  EXPECT_EQ(pairsOf(log, 1.0, 2), (Pairs{{2, 4}, {3, 5}, {4, 5}}));
  // j - i <= 3 includes them again (the bound is inclusive).
  EXPECT_EQ(pairsOf(log, 1.0, 3), (Pairs{{0, 3}, {1, 4}, {2, 4}, {3, 5}, {4, 5}}));
  EXPECT_EQ(pairsOf(log, 1.0, 1), (Pairs{{4, 5}}));  // only neighbours: 1.5 -> 2.5
  EXPECT_EQ(pairsOf(log, 1.0, 0), Pairs{});
}

TEST(PairsOf, TheGapRuleMatchesBenchmarkWording) {
  // 60 scans creeping 0.02 m apart: scan i reaches 1 m at j = i + 50 exactly (the bound), never beyond.
  std::vector<std::pair<double, double>> xy;
  for (int k = 0; k < 60; ++k) xy.emplace_back(0.0, k * 0.02);
  const auto log = logAt(xy);
  const auto p = pairsOf(log, 0.999, 50);
  ASSERT_EQ(p.size(), 10u);  // i = 0..9 have j = i + 50 <= 59
  for (std::size_t k = 0; k < p.size(); ++k) {
    EXPECT_EQ(p[k].first, k);
    EXPECT_EQ(p[k].second, k + 50);
  }
  EXPECT_TRUE(pairsOf(log, 0.999, 49).empty());
}

TEST(PairsOf, UsesTheEuclideanDistanceNotTheIndexOrOneAxis) {
  // 0.8 m on x and 0.8 m on y: 1.13 m away although neither coordinate moved 1 m.
  const auto log = logAt({{0, 0}, {0.8, 0.8}, {0.8, 0.8}});
  EXPECT_EQ(pairsOf(log, 1.0, 50), (Pairs{{0, 1}}));
}

TEST(PairsOf, FirstQualifyingScanEvenIfTheRobotComesBack) {
  // Scan 1 is 1.2 m away, scan 2 back at the start, scan 3 2 m away: i = 0 pairs with 1, not 3.
  const auto log = logAt({{0, 0}, {1.2, 0}, {0, 0}, {2, 0}});
  EXPECT_EQ(pairsOf(log, 1.0, 50), (Pairs{{0, 1}, {1, 2}, {2, 3}}));
}

TEST(PairsOf, NoPairWhenNone) {
  EXPECT_TRUE(pairsOf(logAt({}), 1.0, 50).empty());
  EXPECT_TRUE(pairsOf(logAt({{0, 0}}), 1.0, 50).empty());
  EXPECT_TRUE(pairsOf(logAt({{0, 0}, {0.5, 0}, {0.9, 0.1}, {0.2, -0.3}}), 1.0, 50).empty());  // stays within 1 m
  std::vector<std::pair<double, double>> still(20, {3.0, 4.0});
  EXPECT_TRUE(pairsOf(logAt(still), 1.0, 50).empty());
}

// ---------------------------------------------------------------------------------------------------
// summarize

PairOutcome outcome(double trans, double rot_deg, bool correct, double ms, std::size_t candidates) {
  PairOutcome o;
  o.error.trans = trans;
  o.error.rot = degToRad(rot_deg);
  o.correct = correct;
  o.ms = ms;
  o.candidates = candidates;
  return o;
}

TEST(PairsSummarize, FiguresOnHandMadeOutcomes) {
  const std::vector<PairOutcome> outcomes = {
      outcome(0.10, 1.0, true, 1.0, 10),
      outcome(0.05, 2.0, true, 2.0, 20),
      outcome(0.50, 10.0, false, 3.0, 30),
      outcome(0.20, 1.0, false, 10.0, 40),
  };
  const PairsSummary s = summarize(outcomes);
  EXPECT_EQ(s.pairs, 4u);
  EXPECT_DOUBLE_EQ(s.correct_rate, 0.5);
  EXPECT_NEAR(s.median_trans_err_m, 0.15, 1e-12);         // 0.05 0.10 | 0.20 0.50
  EXPECT_NEAR(s.median_rot_err_deg, 1.5, 1e-9);           // 1 1 | 2 10
  EXPECT_NEAR(s.median_trans_err_correct_m, 0.075, 1e-12); // correct: 0.10 and 0.05
  EXPECT_NEAR(s.median_rot_err_correct_deg, 1.5, 1e-9);    // correct: 1 and 2
  EXPECT_DOUBLE_EQ(s.mean_ms, 4.0);
  EXPECT_DOUBLE_EQ(s.median_ms, 2.5);
  EXPECT_DOUBLE_EQ(s.mean_candidates, 25.0);
}

TEST(PairsSummarize, OddCountAndNoCorrectPair) {
  const std::vector<PairOutcome> outcomes = {
      outcome(1.0, 30.0, false, 5.0, 0),
      outcome(2.0, 10.0, false, 1.0, 0),
      outcome(3.0, 20.0, false, 3.0, 3),
  };
  const PairsSummary s = summarize(outcomes);
  EXPECT_EQ(s.pairs, 3u);
  EXPECT_DOUBLE_EQ(s.correct_rate, 0.0);
  EXPECT_NEAR(s.median_trans_err_m, 2.0, 1e-12);
  EXPECT_NEAR(s.median_rot_err_deg, 20.0, 1e-9);
  EXPECT_DOUBLE_EQ(s.median_trans_err_correct_m, 0.0);  // no correct pair: the empty median, not NaN
  EXPECT_DOUBLE_EQ(s.median_rot_err_correct_deg, 0.0);
  EXPECT_DOUBLE_EQ(s.mean_ms, 3.0);
  EXPECT_DOUBLE_EQ(s.median_ms, 3.0);
  EXPECT_DOUBLE_EQ(s.mean_candidates, 1.0);
}

TEST(PairsSummarize, EmptyIsAllZero) {
  const PairsSummary s = summarize({});
  EXPECT_EQ(s.pairs, 0u);
  EXPECT_EQ(s.correct_rate, 0.0);
  EXPECT_EQ(s.median_trans_err_m, 0.0);
  EXPECT_EQ(s.mean_ms, 0.0);
  EXPECT_EQ(s.median_ms, 0.0);
  EXPECT_EQ(s.mean_candidates, 0.0);
}

// ---------------------------------------------------------------------------------------------------
// pairsJson / pairsTable

const std::vector<std::string> kRequiredKeys = {
    "dataset", "prior", "method", "threads", "pairs", "correct_rate", "median_trans_err_m",
    "median_rot_err_deg", "median_trans_err_correct_m", "mean_ms", "median_ms"};

void expectPairsJson(const std::string& doc) {
  std::vector<std::string> keys;
  ASSERT_EQ(jsonError(doc, &keys), "") << doc;
  for (const auto& k : kRequiredKeys)
    EXPECT_NE(std::find(keys.begin(), keys.end(), k), keys.end()) << "missing key " << k << " in\n" << doc;
  const int py = pythonJsonCheck(doc);
  if (py >= 0) {
    EXPECT_EQ(py, 0) << "python3 rejects:\n" << doc;
  }
}

PairsReport handMadeReport() {
  PairsReport r;
  r.dataset = "office \"quoted\" \\ name";
  r.prior = "noisy";
  r.method = "all";
  r.threads = 2;
  r.outcomes = {outcome(0.10, 1.0, true, 1.0, 10), outcome(0.50, 10.0, false, 3.0, 30)};
  r.outcomes[0].i = 0, r.outcomes[0].j = 4;
  r.outcomes[1].i = 1, r.outcomes[1].j = 5;
  r.summary = summarize(r.outcomes);
  return r;
}

TEST(PairsJson, HasAllKeysAndIsValid) {
  const PairsReport r = handMadeReport();
  const std::string doc = pairsJson(r);
  expectPairsJson(doc);
  EXPECT_NE(doc.find("\"pairs\": 2"), std::string::npos) << doc;
  EXPECT_NE(doc.find("\"threads\": 2"), std::string::npos) << doc;
  EXPECT_NE(doc.find("\"prior\": \"noisy\""), std::string::npos) << doc;
  EXPECT_NE(doc.find("\"correct_rate\": 0.5"), std::string::npos) << doc;
  std::vector<std::string> strings;
  ASSERT_EQ(jsonError(doc, nullptr, &strings), "");
  EXPECT_NE(std::find(strings.begin(), strings.end(), r.dataset), strings.end()) << "dataset not escaped right";
}

TEST(PairsJson, EmptyReportAndNonFiniteFiguresStayValid) {
  PairsReport r;
  r.dataset = "empty";
  r.prior = "none";
  r.method = "all";
  expectPairsJson(pairsJson(r));

  PairsReport bad = handMadeReport();
  bad.summary.mean_ms = std::numeric_limits<double>::quiet_NaN();
  bad.outcomes[0].error.trans = std::numeric_limits<double>::infinity();
  bad.outcomes[1].measure = -std::numeric_limits<double>::infinity();
  expectPairsJson(pairsJson(bad));
}

TEST(PairsTable, HasTheFiguresAndSurvivesLongNames) {
  PairsReport r = handMadeReport();
  r.dataset = "office";
  std::string t = pairsTable(r);
  EXPECT_NE(t.find("| dataset |"), std::string::npos);
  EXPECT_NE(t.find("| office | noisy | all | 2 | 2 | 50.0 |"), std::string::npos) << t;
  EXPECT_TRUE(t.ends_with("|\n")) << t;
  // A long dataset name must not cut the row short.
  r.dataset = std::string(600, 'd');
  t = pairsTable(r);
  EXPECT_NE(t.find(r.dataset + " | noisy | all |"), std::string::npos);
  EXPECT_TRUE(t.ends_with("|\n")) << t.substr(t.size() > 80 ? t.size() - 80 : 0);
}

// ---------------------------------------------------------------------------------------------------
// runPairs

TEST(RunPairs, DatasetNameDropsDirectoryAndLogSuffixes) {
  const std::vector<std::pair<double, double>> still(3, {0.0, 0.0});  // no pair: no matching happens
  EXPECT_EQ(runPairs(logAt(still, "/some/dir/office.log.gz"), {}).dataset, "office");
  EXPECT_EQ(runPairs(logAt(still, "rel/intel.log"), {}).dataset, "intel");
  EXPECT_EQ(runPairs(logAt(still, "plain"), {}).dataset, "plain");
}

TEST(RunPairs, NoPairsGivesAnEmptyValidReport) {
  const std::vector<std::pair<double, double>> still(5, {1.0, 1.0});
  PairsOptions o;
  o.prior = PriorKind::Noisy;
  const PairsReport r = runPairs(logAt(still, "still.log"), o);
  EXPECT_TRUE(r.outcomes.empty());
  EXPECT_EQ(r.summary.pairs, 0u);
  EXPECT_EQ(r.prior, "noisy");
  expectPairsJson(pairsJson(r));
}

TEST(RunPairs, RejectsBadMethodAndThreads) {
  const auto log = logAt({{0, 0}, {0, 0}});
  PairsOptions o;
  o.method = "bogus";
  EXPECT_THROW(runPairs(log, o), InvalidArgument);
  o.method = "default";
  o.threads = -1;
  EXPECT_THROW(runPairs(log, o), InvalidArgument);
}

class RunPairsOffice : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (std::filesystem::exists(kOfficeLog)) log_ = new laser::CarmenLog(laser::readCarmenLog(kOfficeLog));
  }
  static void TearDownTestSuite() {
    delete log_;
    log_ = nullptr;
  }
  void SetUp() override {
    if (!log_) GTEST_SKIP() << kOfficeLog << " not found";
  }
  static laser::CarmenLog* log_;
};
laser::CarmenLog* RunPairsOffice::log_ = nullptr;

TEST_F(RunPairsOffice, LimitTwentyGivesTwentyOutcomesWithReferenceTruth) {
  PairsOptions o;
  o.limit = 20;
  o.threads = 1;
  std::size_t calls = 0, last_done = 0, last_total = 0;
  const PairsReport r = runPairs(*log_, o, [&](std::size_t done, std::size_t total) {
    ++calls;
    EXPECT_EQ(done, last_done + 1);
    last_done = done, last_total = total;
  });
  ASSERT_EQ(r.outcomes.size(), 20u);
  EXPECT_EQ(calls, 20u);
  EXPECT_EQ(last_total, 20u);
  EXPECT_EQ(r.dataset, "office");
  EXPECT_EQ(r.prior, "none");
  EXPECT_EQ(r.method, defaultMethod().name());
  EXPECT_EQ(r.threads, 1);
  EXPECT_EQ(r.summary.pairs, 20u);

  const auto all = pairsOf(*log_, 1.0, 50);
  ASSERT_GE(all.size(), 20u);
  for (std::size_t k = 0; k < r.outcomes.size(); ++k) {
    SCOPED_TRACE("pair " + std::to_string(k));
    const PairOutcome& p = r.outcomes[k];
    EXPECT_EQ(p.i, all[k].first);
    EXPECT_EQ(p.j, all[k].second);
    const Pose2 t = relativePose(log_->scans[p.i].pose, log_->scans[p.j].pose);
    EXPECT_DOUBLE_EQ(p.truth.x, t.x);
    EXPECT_DOUBLE_EQ(p.truth.y, t.y);
    EXPECT_DOUBLE_EQ(p.truth.theta, t.theta);
    // Prior none: the identity.
    EXPECT_EQ(p.initial.x, 0.0);
    EXPECT_EQ(p.initial.y, 0.0);
    EXPECT_EQ(p.initial.theta, 0.0);
    // Error and verdict are consistent with the estimate and the thresholds.
    const PoseError e = poseError(p.truth, p.estimate);
    EXPECT_NEAR(p.error.trans, e.trans, 1e-12);
    EXPECT_NEAR(p.error.rot, e.rot, 1e-12);
    EXPECT_EQ(p.correct, e.trans < 0.15 && e.rot < degToRad(3.0));
    EXPECT_GE(p.ms, 0.0);
    EXPECT_TRUE(std::isfinite(p.estimate.x) && std::isfinite(p.estimate.y) && std::isfinite(p.estimate.theta));
  }
  const PairsSummary s = summarize(r.outcomes);
  EXPECT_EQ(r.summary.correct_rate, s.correct_rate);
  EXPECT_EQ(r.summary.median_trans_err_m, s.median_trans_err_m);
  expectPairsJson(pairsJson(r));
}

TEST_F(RunPairsOffice, NoisyPriorFollowsBenchmarkDraws) {
  PairsOptions o;
  o.prior = PriorKind::Noisy;
  o.limit = 6;
  const PairsReport r = runPairs(*log_, o);
  ASSERT_EQ(r.outcomes.size(), 6u);
  EXPECT_EQ(r.prior, "noisy");

  // Independently, as BENCHMARK.md words it: one std::mt19937 seeded 42, in pair order, dx then dy then
  // dtheta, dx, dy ~ U[-0.3, 0.3] m, dtheta ~ U[-10, 10] deg, T_ij * (dx, dy, dtheta).
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> dxy(-0.3, 0.3);
  std::uniform_real_distribution<double> dth_deg(-10.0, 10.0);
  for (std::size_t k = 0; k < r.outcomes.size(); ++k) {
    SCOPED_TRACE("pair " + std::to_string(k));
    const PairOutcome& p = r.outcomes[k];
    const double dx = dxy(rng);
    const double dy = dxy(rng);
    const double dth = dth_deg(rng) * std::numbers::pi / 180.0;
    ASSERT_LE(std::abs(dx), 0.3);
    ASSERT_LE(std::abs(dth), degToRad(10.0));
    const Pose2 expected = p.truth * Pose2(dx, dy, dth);
    EXPECT_NEAR(p.initial.x, expected.x, 1e-12);
    EXPECT_NEAR(p.initial.y, expected.y, 1e-12);
    EXPECT_NEAR(p.initial.theta, expected.theta, 1e-12);
    // The perturbation in the frame of the truth is the draw itself.
    const Pose2 d = p.truth.inverse() * p.initial;
    EXPECT_NEAR(d.x, dx, 1e-9);
    EXPECT_NEAR(d.y, dy, 1e-9);
    EXPECT_NEAR(d.theta, dth, 1e-9);
  }
}

TEST_F(RunPairsOffice, NoisyPriorDrawsDoNotDependOnTheLimit) {
  PairsOptions o;
  o.prior = PriorKind::Noisy;
  o.limit = 3;
  const PairsReport short_run = runPairs(*log_, o);
  o.limit = 5;
  const PairsReport long_run = runPairs(*log_, o);
  ASSERT_EQ(short_run.outcomes.size(), 3u);
  ASSERT_EQ(long_run.outcomes.size(), 5u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(short_run.outcomes[k].initial.x, long_run.outcomes[k].initial.x);
    EXPECT_EQ(short_run.outcomes[k].initial.y, long_run.outcomes[k].initial.y);
    EXPECT_EQ(short_run.outcomes[k].initial.theta, long_run.outcomes[k].initial.theta);
  }
}


// The matcher refines its distinct starts, the point vote's rotations and peaks and the two polishes in
// its arena: every pair's estimate, measure and candidate counts must be the 1-thread ones, bit for
// bit, at 2, 3 and 8 threads, with and without a prior, on runs where the point vote does run.
TEST_F(RunPairsOffice, EveryMatchIsIdenticalAtEveryThreadCount) {
  std::size_t voted = 0;
  for (PriorKind prior : {PriorKind::None, PriorKind::Noisy}) {
    PairsOptions o;
    o.prior = prior;
    o.limit = 60;
    o.threads = 1;
    const PairsReport serial = runPairs(*log_, o);
    ASSERT_EQ(serial.outcomes.size(), 60u);
    for (int t : {2, 3, 8}) {
      o.threads = t;
      const PairsReport r = runPairs(*log_, o);
      ASSERT_EQ(r.outcomes.size(), serial.outcomes.size());
      for (std::size_t k = 0; k < r.outcomes.size(); ++k) {
        const PairOutcome& a = serial.outcomes[k];
        const PairOutcome& b = r.outcomes[k];
        EXPECT_EQ(a.estimate.x, b.estimate.x) << t << " threads, pair " << k;
        EXPECT_EQ(a.estimate.y, b.estimate.y) << t << " threads, pair " << k;
        EXPECT_EQ(a.estimate.theta, b.estimate.theta) << t << " threads, pair " << k;
        EXPECT_EQ(a.measure, b.measure) << t << " threads, pair " << k;
        EXPECT_EQ(a.candidates, b.candidates) << t << " threads, pair " << k;
      }
    }
  }
  // The point vote (extra refined starts beyond the distinct corner and segment-end ones) ran on some
  // of these pairs, so its parallel paths were compared too.
  const MatcherOptions mo;
  const Matcher matcher(mo);
  const auto pairs = pairsOf(*log_, 1.0, 50);
  for (std::size_t k = 0; k < std::min<std::size_t>(pairs.size(), 60); ++k) {
    const auto [i, j] = pairs[k];
    const PartialMap m1 = laser::extractPartialMap(log_->scans[i].scan, {});
    const PartialMap m2 = laser::extractPartialMap(log_->scans[j].scan, {});
    const MatchResult r = matcher.match(m1, m2, std::nullopt);
    if (r.candidates_refined > mo.refine_top + mo.segment_end_refine) ++voted;
  }
  EXPECT_GT(voted, 0u);
}

}  // namespace
}  // namespace selfloc::test
