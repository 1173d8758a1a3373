// Batch integration (issue 3, protocol P3) on selfloc's simulated office and on the real Radish logs.
// Release only (the dataset label): a whole log is too slow for the sanitizer pass. Floors sit a
// little beyond what was measured on 2026-12-12 (README; scan-to-submap refinement, relocalized loops
// and covariance-weighted pose graph), so a regression fails.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "robot/protocols/integrate_log.h"
#include "robot/protocols/integration_outputs.h"
#include "robot/io/trajectory.h"
#include "sensors/sim/laser_sim.h"
#include "shared_logs.h"

namespace selfloc {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

AlignedErrors errorsOf(const laser::CarmenLog& log, const IntegrationResult& r) {
  return *reportOf(log, r, true, true).errors;
}

// How far the integrated step k-1 -> k is from the reference's.
PoseError stepError(const laser::CarmenLog& log, const IntegrationResult& r, std::size_t k) {
  return poseError(relativePose(log.scans[k - 1].pose, log.scans[k].pose), r.poses[k - 1].inverse() * r.poses[k]);
}

TEST(IntegrateSimulated, OfficeWithoutOdometryBelowFiveCentimetres) {
  const laser::CarmenLog log = laser::readCarmenLog(std::string(SELFLOC_DATA_DIR) + "/office.log");
  IntegrateOptions o;
  o.use_odometry = false;  // the prior comes from the matcher alone
  const IntegrationResult r = integrateLog(log, o);
  const AlignedErrors e = errorsOf(log, r);
  EXPECT_EQ(r.odometry_intervals, 0u);
  EXPECT_EQ(r.searched, r.poses.size() - 1);  // every step placed by the window-search hypotheses
  EXPECT_LT(e.ate_rmse_m, 0.05);  // measured 0.008 m
  // Issue #3's RPE(1 m) target, 0.03 m and 1 degree, where the reference poses are exact (on the real
  // logs their own noise is about 3.5 cm: README, P3).
  EXPECT_LT(e.rpe_trans_m, 0.03);  // measured 0.0035 m
  EXPECT_LT(e.rpe_rot_deg, 1.0);   // measured 0.037 deg
  EXPECT_GT(r.loops, 0u);
}

// The paper's Figures 11-12: a door open in one pass and closed in the next must not cause a wrong
// match. Two doors the route does not go through change state between the passes.
TEST(IntegrateSimulated, DoorsChangingBetweenPassesCauseNoWrongMatch) {
  const sim::FloorPlan plan = sim::readFloorPlan(std::string(SELFLOC_DATA_DIR) + "/office.plan");
  sim::LaserSimOptions so;
  so.passes = 2;
  so.closed_doors_per_pass = {{}, {"office_w", "office_e"}};
  laser::CarmenLog log = sim::simulateLog(plan, so);
  IntegrateOptions o;
  o.use_odometry = false;
  const IntegrationResult r = integrateLog(log, o);
  const AlignedErrors e = errorsOf(log, r);
  EXPECT_LT(e.ate_rmse_m, 0.05);
  // Every sequential step is right to 5 cm / 1 degree: no scan was matched onto a wrong place.
  for (std::size_t k = 1; k < r.poses.size(); ++k) {
    const PoseError d = stepError(log, r, k);
    EXPECT_LT(d.trans, 0.05) << "scan " << k;
    EXPECT_LT(d.rot, degToRad(1.0)) << "scan " << k;
  }
}

// The result is the same at every thread count: the matcher's reduction, the localizer and the pose
// graph are deterministic, and everything else runs in order.
TEST(IntegrateSimulated, SameResultAtEveryThreadCount) {
  const laser::CarmenLog log = laser::readCarmenLog(std::string(SELFLOC_DATA_DIR) + "/office.log");
  IntegrateOptions o;
  o.threads = 1;
  const IntegrationResult one = integrateLog(log, o);
  o.threads = 2;
  const IntegrationResult two = integrateLog(log, o);
  ASSERT_EQ(one.poses.size(), two.poses.size());
  for (std::size_t k = 0; k < one.poses.size(); ++k) {
    EXPECT_EQ(one.poses[k].x, two.poses[k].x) << k;
    EXPECT_EQ(one.poses[k].y, two.poses[k].y) << k;
    EXPECT_EQ(one.poses[k].theta, two.poses[k].theta) << k;
  }
  EXPECT_EQ(one.loops, two.loops);
  EXPECT_EQ(one.fallbacks, two.fallbacks);
}

// The local restarts of a step placed by hypotheses (IntegrateOptions::search_restart_offset): a grid
// of 26 starts around each contender, none around a placement that scored too little or one that
// repeats an earlier contender.
TEST(IntegrateRestarts, GridAroundEachDistinctContender) {
  IntegrateOptions o;
  const double d = o.search_restart_offset, r = degToRad(o.search_restart_rotation_deg);
  const Pose2 a(1, 0, 0.1), b(1.05, 0.02, 0.11), c(3, 1, -0.5), low(-2, 0, 0);
  const std::vector<std::pair<double, Pose2>> scored = {
      {0.50, a}, {0.46, b}, {0.50 - o.alternative_margin + 0.01, c}, {0.50 - o.alternative_margin - 0.01, low}};
  const std::vector<Pose2> starts = restartStarts(scored, 0.50, o);
  ASSERT_EQ(starts.size(), 2u * 26u);  // b lies within half a step of a
  const auto has = [&](const Pose2& p) {
    return std::any_of(starts.begin(), starts.end(), [&](const Pose2& s) {
      return std::abs(s.x - p.x) < 1e-12 && std::abs(s.y - p.y) < 1e-12 && std::abs(s.theta - p.theta) < 1e-12;
    });
  };
  EXPECT_TRUE(has(Pose2(a.x + d, a.y, a.theta)));
  EXPECT_TRUE(has(Pose2(a.x - d, a.y + d, a.theta - r)));
  EXPECT_TRUE(has(Pose2(c.x + d, c.y + d, c.theta + r)));
  EXPECT_FALSE(has(a));  // the contender itself was refined already
  EXPECT_FALSE(has(Pose2(low.x + d, low.y, low.theta)));
  o.search_restart_offset = 0;
  EXPECT_TRUE(restartStarts(scored, 0.50, o).empty());
}

// Orebro's step 213 (no odometry; 2 m ahead and 9 degrees turned, a third of its returns on the
// submap): the window search's poses refine to optima 0.36 m or 7 degrees off, and a restart
// around them finds the one at the truth, which scores better. Without loop closure, so the
// sequential step itself is checked.
TEST(IntegrateRestarts, OrebroLowOverlapStepLandsAtTheTruth) {
  REQUIRE_SHARED_LOG(log, "orebro");
  IntegrateOptions o;
  o.loop_closure = false;
  const IntegrationResult r = integrateLog(log, o);
  const std::size_t k = 213;
  ASSERT_GT(r.poses.size(), k);
  const PoseError d = stepError(log, r, k);
  EXPECT_LT(d.trans, 0.1);  // measured 0.04 m (0.30 m without the restarts)
  EXPECT_LT(d.rot, degToRad(2.0));  // measured 0.5 degrees (7.0 without)
}

// Orebro's closing loop (scans 228-236 back at scans 0-3): a door or people changed the place, so
// only 48% of the returns agree and 16% land in space the first scans saw empty. It is a marginal
// loop (LoopClosureOptions::marginal_min_point_inliers) the closed estimate predicts, and it joins
// the graph in the second round.
TEST(IntegrateMarginalLoops, OrebroClosingLoopJoinsTheGraph) {
  REQUIRE_SHARED_LOG(log, "orebro");
  const IntegrationResult r = integrateLog(log, IntegrateOptions{});
  const auto closing = std::find_if(r.loop_edges.begin(), r.loop_edges.end(),
                                    [](const CovarianceEdge& e) { return e.from <= 3 && e.to >= 228; });
  ASSERT_NE(closing, r.loop_edges.end());
  const PoseError d = poseError(relativePose(log.scans[closing->from].pose, log.scans[closing->to].pose), closing->T_from_to);
  EXPECT_LT(d.trans, 0.15);  // measured 0.08 m
  EXPECT_LT(d.rot, degToRad(3.0));  // measured 1.8 degrees
}

// Csail's odometry turns more than 5 degrees wrong in 188 of its 405 steps. At steps 17, 23 and 363
// the segment match is within a degree of the reference but below min_measure_fraction (a few walls
// shared with the local map), and the prior's basin ends 6-10 degrees off with half the returns
// agreeing: the weak match, refined after the prior (weak_match_margin), holds many more. Without
// loop closure, so the sequential steps themselves are checked.
TEST(IntegrateWeakMatches, CsailLowMeasureStepsKeepTheirHeading) {
  REQUIRE_SHARED_LOG(log, "csail");
  IntegrateOptions o;
  o.loop_closure = false;
  const IntegrationResult r = integrateLog(log, o);
  ASSERT_EQ(r.poses.size(), log.scans.size());
  // Measured 0.6, 0.9 and 0.1 degrees (6.5, 10.6 and 9.6 without the weak matches).
  for (const std::size_t k : {17u, 23u, 363u}) {
    const PoseError d = stepError(log, r, k);
    EXPECT_LT(d.rot, degToRad(2.0)) << "step " << k;
    EXPECT_LT(d.trans, 0.06) << "step " << k;  // measured 0.025, 0.022, 0.051 m
  }
  const AlignedErrors e = errorsOf(log, r);
  EXPECT_LT(e.rpe_rot_deg, 0.9);  // measured 0.78 deg (1.08 without)
}

struct RealFloor {
  const char* dataset;
  double max_ate_m, max_rpe_trans_m, max_rpe_rot_deg, min_free_iou;
};

class IntegrateReal : public ::testing::TestWithParam<RealFloor> {};

TEST_P(IntegrateReal, ErrorsAndMapWithinFloors) {
  const RealFloor f = GetParam();
  std::string name = f.dataset;  // test names cannot hold '-'
  std::replace(name.begin(), name.end(), '_', '-');
  REQUIRE_SHARED_LOG(log, name);
  const IntegrationResult r = integrateLog(log, IntegrateOptions{});
  const IntegrationReport rep = reportOf(log, r, true, true);
  EXPECT_LT(rep.errors->ate_rmse_m, f.max_ate_m);
  EXPECT_LT(rep.errors->rpe_trans_m, f.max_rpe_trans_m);
  EXPECT_LT(rep.errors->rpe_rot_deg, f.max_rpe_rot_deg);
  EXPECT_GT(*rep.map_free_iou, f.min_free_iou);
}

// Issue 3's targets are ATE 0.10 m on intel and aces; csail, freiburg-101, fhw and orebro guard the rest.
INSTANTIATE_TEST_SUITE_P(
    Radish, IntegrateReal,
    ::testing::Values(RealFloor{"intel", 0.08, 0.040, 0.62, 0.90},         // measured 0.062 m, 0.036 m, 0.54 deg, 0.935
                      RealFloor{"aces", 0.10, 0.053, 0.40, 0.89},          // measured 0.089 m, 0.048 m, 0.33 deg, 0.925
                      RealFloor{"csail", 0.12, 0.042, 0.85, 0.84},         // measured 0.096 m, 0.037 m, 0.73 deg, 0.875
                      RealFloor{"freiburg_101", 0.075, 0.047, 0.31, 0.87},  // measured 0.062 m, 0.043 m, 0.27 deg, 0.901
                      RealFloor{"fhw", 0.17, 0.056, 0.50, 0.88},           // measured 0.128 m, 0.052 m, 0.44 deg, 0.922
                      // ODOM on 17 of 236 steps: the rest placed by window-search hypotheses.
                      RealFloor{"orebro", 0.13, 0.045, 0.45, 0.84}),       // measured 0.108 m, 0.036 m, 0.36 deg, 0.871
    [](const auto& info) { return std::string(info.param.dataset); });

// Killing a run at any moment leaves no partial output: every file under its final name is the
// complete file a full run writes (outputs are deterministic; report.json holds a time, so it is
// checked for being whole instead).
TEST(IntegrateOutputs, KilledRunsLeaveNoPartialFile) {
  const std::string bin = std::string(SELFLOC_BIN_DIR) + "/selfloc";
  if (!fs::exists(bin)) GTEST_SKIP() << bin << " is not built";
  const fs::path root = fs::temp_directory_path() / ("selfloc-kill-" + std::to_string(::getpid()));
  fs::remove_all(root);
  const std::string log = std::string(SELFLOC_DATA_DIR) + "/office.log";
  const fs::path full = root / "full";
  ASSERT_EQ(std::system((bin + " integrate " + log + " --out " + full.string() + " > /dev/null").c_str()), 0);
  const char* files[] = {"trajectory.tum", "map.yaml", "map.pgm", "map.png", "segments.svg", "report.json"};
  for (int k = 0; k < 8; ++k) {
    const fs::path dir = root / ("killed" + std::to_string(k));
    const double delay = 1.0 + 0.5 * k;  // seconds: across the run and its writing at the end
    const std::string cmd = "timeout -s KILL " + std::to_string(delay) + " " + bin + " integrate " + log +
                            " --out " + dir.string() + " > /dev/null 2>&1";
    (void)std::system(cmd.c_str());
    for (const char* name : files) {
      const fs::path p = dir / name;
      if (!fs::exists(p)) continue;
      if (std::string(name) == "report.json") {
        const std::string s = slurp(p);
        EXPECT_NE(s.find("\"rpe_rot_deg\""), std::string::npos) << p;
        EXPECT_EQ(s.back(), '\n') << p;
      } else {
        EXPECT_EQ(slurp(p), slurp(full / name)) << p << " is not the complete file";
      }
    }
  }
  fs::remove_all(root);
}

}  // namespace
}  // namespace selfloc
