// Protocol P2 on the real Radish logs in ../shared/datasets: localize scans in the map of the even
// scans with no prior. The floors sit a little under what was measured (README, 2026-12-12); the
// pipeline is deterministic, so only a regression can cross them.
#include <gtest/gtest.h>

#include "robot/protocols/relocalize_protocol.h"
#include "shared_logs.h"

namespace selfloc {
namespace {

struct Floor {
  const char* dataset;
  std::size_t scans_per_query;
  double min_correct_rate;  // measured: see each row
};

class P2Floors : public ::testing::TestWithParam<Floor> {};

TEST_P(P2Floors, CorrectRateAboveFloor) {
  const Floor f = GetParam();
  REQUIRE_SHARED_LOG(log, f.dataset);
  RelocalizeOptions o;
  o.scans_per_query = f.scans_per_query;
  const RelocalizeReport r = runRelocalize(log, o);
  RecordProperty("correct_rate", std::to_string(r.summary.correct_rate));
  EXPECT_GT(r.summary.queries, 40u);
  EXPECT_GE(r.summary.correct_rate, f.min_correct_rate) << f.dataset << " scans " << f.scans_per_query;
  EXPECT_LT(r.summary.median_trans_err_m, 0.06);
  // The confidence means something: wrong answers are less sure than right ones on average.
  double conf_right = 0, conf_wrong = 0;
  std::size_t right = 0, wrong = 0;
  for (const auto& q : r.outcomes) (q.correct ? (conf_right += q.confidence, ++right) : (conf_wrong += q.confidence, ++wrong));
  if (right > 0 && wrong > 0) {
    EXPECT_GT(conf_right / right, conf_wrong / wrong);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Radish, P2Floors,
    ::testing::Values(Floor{"intel", 1, 0.94},   // measured 96.7% (88 of 91)
                      Floor{"intel", 3, 0.96},   // measured 98.9% (90 of 91)
                      Floor{"aces", 1, 0.88},    // measured 90.9% (40 of 44)
                      Floor{"aces", 3, 0.95},    // measured 97.7% (43 of 44)
                      Floor{"csail", 1, 0.92},   // measured 95.1% (39 of 41)
                      Floor{"csail", 3, 0.97},   // measured 100% (41 of 41)
                      Floor{"fhw", 1, 0.91},     // measured 93.9% (46 of 49)
                      // measured 98.0% (48 of 49): the one miss, query 61, is scan 61 with scans 57 and
                      // 59 placed by reference poses taken while the robot spun on the spot (scan 57
                      // alone fits the map best 9 degrees off its reference), so the partial map does
                      // not fit the map anywhere near the reference. 97% is issue #4's target.
                      Floor{"fhw", 3, 0.97}),
    [](const auto& info) {
      return std::string(info.param.dataset) + "_" + std::to_string(info.param.scans_per_query) + "scans";
    });

// Every parallel result equals the serial one, on real data too.
TEST(P2Threads, TwoThreadsGiveTheSerialEstimates) {
  REQUIRE_SHARED_LOG(log, "aces");
  RelocalizeOptions o;
  o.limit = 20;
  o.threads = 1;
  const RelocalizeReport a = runRelocalize(log, o);
  o.threads = 2;
  const RelocalizeReport b = runRelocalize(log, o);
  ASSERT_EQ(a.outcomes.size(), b.outcomes.size());
  for (std::size_t k = 0; k < a.outcomes.size(); ++k) {
    EXPECT_EQ(a.outcomes[k].estimate.x, b.outcomes[k].estimate.x) << k;
    EXPECT_EQ(a.outcomes[k].estimate.y, b.outcomes[k].estimate.y) << k;
    EXPECT_EQ(a.outcomes[k].estimate.theta, b.outcomes[k].estimate.theta) << k;
    EXPECT_EQ(a.outcomes[k].score, b.outcomes[k].score) << k;
  }
}

}  // namespace
}  // namespace selfloc
