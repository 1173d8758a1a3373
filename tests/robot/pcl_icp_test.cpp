// The PCL ICP peer (sensors/laser/pcl_icp.h): it recovers a known SE(2) transform of a synthetic
// L-shaped point set and leaves degenerate input alone. Built into robot_tests because only
// selfloc::robot links the PCL target; skipped when the build has no PCL.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "engine/geometry/pose2.h"

#ifdef SELFLOC_HAVE_PCL_ICP
#include "sensors/laser/pcl_icp.h"
#endif

namespace selfloc::test {
namespace {

#ifdef SELFLOC_HAVE_PCL_ICP
// Two walls meeting at the origin, 4 m along x and 3 m along y, a point every `step` metres, each moved
// along its wall by jitter * (k * golden ratio mod 1). Scan 1 samples them every 1 cm, scan 2 every 5 cm
// at irregular places: when both sample the walls at the same places, point-to-point ICP settles on a
// wrong sampling phase (measured: 11 cm / 1.9 deg off for 0.2, -0.1, 5 deg), which a real pair of scans
// never offers.
std::vector<Vec2> lShape(double step, double jitter) {
  std::vector<Vec2> pts;
  const auto shift = [&](int k) { return jitter * std::fmod(k * 0.6180339887498949, 1.0); };
  int k = 0;
  for (int i = 0; i * step <= 4.0 + 1e-9; ++i, ++k) pts.emplace_back(std::min(4.0, i * step + shift(k)), 0.0);
  for (int i = 1; i * step <= 3.0 + 1e-9; ++i, ++k) pts.emplace_back(0.0, std::min(3.0, i * step + shift(k)));
  return pts;
}

// The walls as scan 2 sees them from pose T_1_2 of scan 1's frame.
std::vector<Vec2> seenFrom(const Pose2& T_1_2) {
  const Pose2 T_2_1 = T_1_2.inverse();
  std::vector<Vec2> out;
  for (const Vec2& p : lShape(0.05, 0.04)) out.push_back(T_2_1.apply(p));
  return out;
}

void expectRecovers(const laser::PclIcpOptions& options) {
  const Pose2 truth(0.2, -0.1, degToRad(5.0));
  const auto r = laser::pclIcpAlign(lShape(0.01, 0.0), seenFrom(truth), Pose2(), options);
  const PoseError e = poseError(truth, r.T_1_2);
  EXPECT_LT(e.trans, 0.01);
  EXPECT_LT(radToDeg(e.rot), 0.2);
  EXPECT_GT(r.iterations, 0);
}

TEST(PclIcp, RecoversAKnownTransformOfAnLShapeWithTheDefaultOptions) { expectRecovers({}); }

TEST(PclIcp, RecoversAKnownTransformWithTheWideScheduleOfPriorNone) {
  laser::PclIcpOptions o;
  o.stages = {{10.0, 50}, {3.0, 50}, {1.0, 50}, {0.5, 50}, {0.25, 50}, {0.1, 50}};
  expectRecovers(o);
}

TEST(PclIcp, RecoversAKnownTransformWithReciprocalCorrespondences) {
  laser::PclIcpOptions o;
  o.stages = {{1.0, 100}};
  o.reciprocal_correspondences = true;
  expectRecovers(o);
}

TEST(PclIcp, FewerThanThreePointsReturnTheInitialGuess) {
  const Pose2 initial(0.3, -0.2, 0.1);
  const auto points1 = lShape(0.01, 0.0);
  const std::vector<Vec2> two{{1.0, 0.0}, {0.0, 1.0}};
  for (const auto& [a, b] : {std::pair{points1, two}, std::pair{two, points1}, std::pair{two, two}}) {
    const auto r = laser::pclIcpAlign(a, b, initial);
    EXPECT_EQ(r.T_1_2.x, initial.x);
    EXPECT_EQ(r.T_1_2.y, initial.y);
    EXPECT_EQ(r.T_1_2.theta, initial.theta);
    EXPECT_FALSE(r.converged);
    EXPECT_EQ(r.iterations, 0);
  }
}

TEST(PclIcp, MaxRangeDropsFarPoints) {
  // Every point farther than 5 mm from the origin is dropped: only the corner remains, so the
  // initial guess comes back.
  laser::PclIcpOptions o;
  o.max_range = 0.005;
  const auto points1 = lShape(0.01, 0.0);
  const auto r = laser::pclIcpAlign(points1, points1, Pose2(0.1, 0.0, 0.0), o);
  EXPECT_EQ(r.T_1_2.x, 0.1);
  EXPECT_EQ(r.iterations, 0);
}
#else
TEST(PclIcp, NotBuilt) { GTEST_SKIP() << "this build has no PCL ICP peer (SELFLOC_WITH_PCL=OFF)"; }
#endif

}  // namespace
}  // namespace selfloc::test
