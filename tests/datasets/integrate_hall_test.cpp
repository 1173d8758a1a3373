// Batch integration (issue 14) where it is hard: acapulco, an open convention-centre hall (walls far,
// pillars and clutter), with its ATE and fallback count; and --no-odometry (the paper's own setting)
// on the shared logs where it holds. Release only (the dataset label). Floors sit a little beyond
// what was measured (docs/integration.md), so a regression fails.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "robot/protocols/integrate_log.h"
#include "robot/protocols/integration_outputs.h"
#include "shared_logs.h"

namespace selfloc {
namespace {

struct HallFloor {
  const char* dataset;
  bool odometry;
  double anchored_min_inliers;  // IntegrateOptions::anchored_min_inliers (0: the default, off)
  bool step_check;              // IntegrateOptions::step_check (false: the default)
  double max_ate_m;
  std::size_t max_fallbacks;
};

class IntegrateHard : public ::testing::TestWithParam<HallFloor> {};

TEST_P(IntegrateHard, AteAndFallbacksWithinFloors) {
  const HallFloor f = GetParam();
  std::string name = f.dataset;  // test names cannot hold '-'
  std::replace(name.begin(), name.end(), '_', '-');
  REQUIRE_SHARED_LOG(log, name);
  IntegrateOptions o;
  o.use_odometry = f.odometry;
  o.anchored_min_inliers = f.anchored_min_inliers;
  o.step_check = f.step_check;
  o.threads = 2;
  const IntegrationResult r = integrateLog(log, o);
  const IntegrationReport rep = reportOf(log, r, f.odometry, true);
  ASSERT_TRUE(rep.errors);
  EXPECT_LT(rep.errors->ate_rmse_m, f.max_ate_m);
  EXPECT_LE(r.fallbacks, f.max_fallbacks);
}

// acapulco by default, with the hall setting of docs/integration.md (odometry-anchored refinement at
// 0.25) and with the step check; --no-odometry where it holds (intel, freiburg-101; fhw, orebro,
// csail and aces do not yet).
INSTANTIATE_TEST_SUITE_P(
    Radish, IntegrateHard,
    ::testing::Values(HallFloor{"acapulco", true, 0.0, false, 0.85, 190},     // measured 0.781 m, 180 fallbacks
                      HallFloor{"acapulco", true, 0.25, false, 0.40, 30},     // measured 0.349 m, 24 fallbacks
                      HallFloor{"acapulco", true, 0.0, true, 0.85, 90},       // measured 0.765 m, 79 fallbacks
                      HallFloor{"intel", false, 0.0, false, 0.07, 2},          // measured 0.059 m, 0 fallbacks
                      HallFloor{"freiburg_101", false, 0.0, false, 0.075, 2}), // measured 0.064 m, 0 fallbacks
    [](const auto& info) {
      std::string name = std::string(info.param.dataset) + (info.param.odometry ? "" : "_no_odometry");
      if (info.param.anchored_min_inliers > 0) name += "_anchored";
      if (info.param.step_check) name += "_step_check";
      return name;
    });

}  // namespace
}  // namespace selfloc
