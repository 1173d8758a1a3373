// The simulated hall of `coop simulate`: deterministic from its seed, measurements consistent with the
// truth, and the distributed fleet equal to the centralized filter on it (the in-process message
// exchange), with the cooperative estimate better than dead reckoning.
#include <gtest/gtest.h>

#include "engine/cooperative/centralized_filter.h"
#include "engine/cooperative/distributed_filter.h"
#include "engine/error.h"
#include "robot/coop/hall_scenario.h"

namespace selfloc::coop {
namespace {

TEST(CoopScenario, SameSeedSameWorld) {
  HallOptions o;
  o.robots = 5;
  o.steps = 30;
  o.seed = 9;
  const HallScenario a = makeHallScenario(o), b = makeHallScenario(o);
  ASSERT_EQ(a.steps.size(), b.steps.size());
  std::size_t ms = 0;
  for (std::size_t t = 0; t < a.steps.size(); ++t) {
    ASSERT_EQ(a.steps[t].measurements.size(), b.steps[t].measurements.size());
    for (std::size_t q = 0; q < a.steps[t].measurements.size(); ++q) EXPECT_EQ(a.steps[t].measurements[q].z, b.steps[t].measurements[q].z);
    for (int k = 0; k < o.robots; ++k) EXPECT_EQ(a.truth[t][static_cast<std::size_t>(k)], b.truth[t][static_cast<std::size_t>(k)]);
    ms += a.steps[t].measurements.size();
    // Measurements in turn order (by measuring robot).
    for (std::size_t q = 1; q < a.steps[t].measurements.size(); ++q)
      EXPECT_LE(a.steps[t].measurements[q - 1].robot_i, a.steps[t].measurements[q].robot_i);
  }
  EXPECT_GT(ms, 20u);
  o.seed = 10;
  EXPECT_NE(makeHallScenario(o).truth.back()[0], a.truth.back()[0]);
  o.robots = 0;
  EXPECT_THROW(makeHallScenario(o), InvalidArgument);
}

TEST(CoopScenario, FleetEqualsCentralizedAndBeatsDeadReckoning) {
  HallOptions o;
  o.robots = 6;
  o.steps = 150;
  o.seed = 4;
  const HallScenario s = makeHallScenario(o);
  CentralizedFilter central(s.initial_estimate, s.initial_covariance);
  DistributedFleet fleet(s.initial_estimate, s.initial_covariance);
  const CentralizedRun cr = runCentralized(s, central);
  const DistributedRun dr = runDistributed(s, fleet);
  EXPECT_EQ(cr.applied, dr.applied);
  EXPECT_GT(cr.applied, 100);
  EXPECT_LT(maxRelativeDifference(fleet.jointState(), fleet.jointCovariance(), central.state(), central.covariance()), 1e-9);
  CentralizedFilter dead(s.initial_estimate, s.initial_covariance);
  for (std::size_t t = 1; t < s.steps.size(); ++t)
    for (int k = 0; k < o.robots; ++k) dead.predict(k, s.steps[t].odometry[static_cast<std::size_t>(k)]);
  double e_coop = 0, e_dead = 0;
  for (int k = 0; k < o.robots; ++k) {
    e_coop += (fleet.robot(k).pose() - s.truth.back()[static_cast<std::size_t>(k)]).head<2>().squaredNorm();
    e_dead += (dead.pose(k) - s.truth.back()[static_cast<std::size_t>(k)]).head<2>().squaredNorm();
  }
  EXPECT_LT(e_coop, 0.25 * e_dead);
}

}  // namespace
}  // namespace selfloc::coop
