// Protocol P1 on the real Radish logs in ../shared/datasets. The floors sit a little under what was
// measured (README, 2026-12-12), so that a regression fails while run-to-run noise (none: the
// pipeline is deterministic) cannot.
#include <gtest/gtest.h>

#include "robot/protocols/pairs_protocol.h"
#include "shared_logs.h"

namespace selfloc {
namespace {

struct Floor {
  const char* dataset;
  PriorKind prior;
  double min_correct_rate;       // measured: see the comment of each row
  double max_median_trans_err_m; // of the correct pairs
};

class P1Floors : public ::testing::TestWithParam<Floor> {};

TEST_P(P1Floors, CorrectRateAboveFloor) {
  const Floor f = GetParam();
  REQUIRE_SHARED_LOG(log, f.dataset);
  PairsOptions o;
  o.prior = f.prior;
  const PairsReport r = runPairs(log, o);
  const auto& s = r.summary;
  RecordProperty("correct_rate", std::to_string(s.correct_rate));
  EXPECT_GT(s.pairs, 200u);
  EXPECT_GE(s.correct_rate, f.min_correct_rate) << f.dataset << " prior " << r.prior;
  EXPECT_LE(s.median_trans_err_correct_m, f.max_median_trans_err_m);
}

INSTANTIATE_TEST_SUITE_P(
    Radish, P1Floors,
    ::testing::Values(Floor{"intel", PriorKind::None, 0.80, 0.05},   // measured 81.5%
                      Floor{"aces", PriorKind::None, 0.85, 0.05},    // measured 86.1%
                      Floor{"orebro", PriorKind::None, 0.84, 0.05},  // measured 85.3%
                      Floor{"intel", PriorKind::Noisy, 0.83, 0.05},  // measured 85.3%
                      Floor{"aces", PriorKind::Noisy, 0.86, 0.05}),  // measured 88.8%
    [](const auto& info) {
      return std::string(info.param.dataset) + "_" + priorKindName(info.param.prior);
    });

// Every parallel result equals the serial one, on real data too.
TEST(P1Threads, TwoThreadsGiveTheSerialEstimates) {
  REQUIRE_SHARED_LOG(log, "aces");
  PairsOptions o;
  o.limit = 150;
  o.threads = 1;
  const PairsReport one = runPairs(log, o);
  o.threads = 2;
  const PairsReport two = runPairs(log, o);
  ASSERT_EQ(one.outcomes.size(), two.outcomes.size());
  for (std::size_t k = 0; k < one.outcomes.size(); ++k) {
    EXPECT_EQ(one.outcomes[k].estimate.x, two.outcomes[k].estimate.x) << k;
    EXPECT_EQ(one.outcomes[k].estimate.y, two.outcomes[k].estimate.y) << k;
    EXPECT_EQ(one.outcomes[k].estimate.theta, two.outcomes[k].estimate.theta) << k;
    EXPECT_EQ(one.outcomes[k].measure, two.outcomes[k].measure) << k;
  }
}

}  // namespace
}  // namespace selfloc
