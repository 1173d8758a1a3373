// A corridor whose walls carry no feature fixes a scan across the corridor and in heading, and
// leaves it open along the corridor: a step placed there must take its along-corridor motion from
// the prior (odometry, or the last motion without it) and must not claim to know it (its covariance,
// as the pose graph gets it, must cover its error). A match that slides along the corridor to
// wherever the refinement stopped, with the confidence of the well-fixed directions, is the alias
// that bends a loop-closed trajectory.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "engine/mapping/integrator.h"
#include "engine/mapping/pose_graph_covariance.h"
#include "test_maps.h"

namespace selfloc {
namespace {

// Walls at y = +-1 far beyond the laser's 30 m on either side, directed with the corridor on their
// left.
std::vector<Segment> corridorWalls() { return {{{500, 1}, {-500, 1}}, {{-500, -1}, {500, -1}}}; }

// The partial map a robot at `pose` sees: the two walls' visible pieces (from its returns) and its
// free space, in its own frame.
PartialMap scanAt(const Pose2& pose) {
  const std::vector<Segment> walls = corridorWalls();
  PartialMap m;
  m.free_space = testing::castFreeSpace(walls, pose);
  const Pose2 to_robot = pose.inverse();
  for (const Segment& w : walls) {
    double lo = 1e9, hi = -1e9;  // world x of the returns on this wall
    for (std::size_t k = 0; k < m.free_space.range.size(); ++k) {
      const double r = m.free_space.range[k];
      if (r <= 0) continue;
      const double a = pose.theta + m.free_space.angle_min + static_cast<double>(k) * m.free_space.angle_increment;
      const Vec2 p = pose.translation() + r * Vec2(std::cos(a), std::sin(a));
      if (std::abs(p.y() - w.a.y()) > 1e-6) continue;
      lo = std::min(lo, p.x()), hi = std::max(hi, p.x());
    }
    if (hi <= lo) continue;
    // Directed like the wall.
    const Segment piece = w.a.x() > w.b.x() ? Segment{{hi, w.a.y()}, {lo, w.a.y()}} : Segment{{lo, w.a.y()}, {hi, w.a.y()}};
    m.segments.push_back(piece.transformed(to_robot));
  }
  return m;
}

struct Drive {
  std::vector<Pose2> truth;
  std::vector<PartialMap> maps;
};

// 25 scans 0.3 m apart along the corridor, weaving a few centimetres across it and a degree or two
// in heading (so the across and heading directions are exercised too).
Drive drive() {
  Drive d;
  for (int k = 0; k < 25; ++k) {
    const Pose2 p(0.3 * k, 0.05 * std::sin(0.7 * k), degToRad(2.0) * std::sin(0.5 * k));
    d.truth.push_back(p);
    d.maps.push_back(scanAt(p));
  }
  return d;
}

IntegrateOptions corridorOptions(bool odometry) {
  IntegrateOptions o;
  o.use_odometry = odometry;
  o.loop_closure = false;  // the steps themselves are under test
  o.threads = 1;
  return o;
}

// The covariance the pose graph gives step k (LoopClosureOptions' defaults).
Eigen::Matrix3d stepCovariance(const IntegrationResult& r, std::size_t k) {
  const LoopClosureOptions lo;
  const Pose2 T = r.poses[k - 1].inverse() * r.poses[k];
  if (r.fallback[k] || r.step_hessian[k].isZero())
    return Eigen::Vector3d(lo.fallback_sigma_translation * lo.fallback_sigma_translation,
                           lo.fallback_sigma_translation * lo.fallback_sigma_translation,
                           lo.fallback_sigma_rotation * lo.fallback_sigma_rotation)
        .asDiagonal();
  return registrationCovariance(r.step_hessian[k], T, lo.point_sigma, lo.min_sigma_translation, lo.min_sigma_rotation,
                                lo.max_sigma_translation, lo.max_sigma_rotation);
}

// Step k's errors in the corridor's frame (the first scan's pose is the truth's, the origin): along
// the corridor (the step's x motion against the truth's), across it and in heading (scan k's
// absolute y and heading, which the walls fix), and the step's claimed standard deviations along and
// across the corridor (its covariance turned from scan k-1's frame into the corridor's).
struct StepCheck {
  double along, across, theta;
  double sigma_along, sigma_across;
};
StepCheck check(const Drive& d, const IntegrationResult& r, std::size_t k) {
  const Pose2& e0 = r.poses[k - 1];
  const Pose2& e1 = r.poses[k];
  const Pose2& t0 = d.truth[k - 1];
  const Pose2& t1 = d.truth[k];
  const Eigen::Matrix2d R = Eigen::Rotation2Dd(e0.theta).toRotationMatrix();
  const Eigen::Matrix2d C = R * stepCovariance(r, k).topLeftCorner<2, 2>() * R.transpose();
  return {(e1.x - e0.x) - (t1.x - t0.x), e1.y - t1.y, wrapAngle(e1.theta - t1.theta), std::sqrt(C(0, 0)),
          std::sqrt(C(1, 1))};
}

TEST(IntegrationCorridor, OdometryDecidesAlongTheCorridorAndTheWallsAcross) {
  const Drive d = drive();
  // Odometry off by 4 cm along the corridor and 3 cm across on every step, 0.5 degree in heading:
  // the walls must correct across and in heading, the odometry stands along.
  ScanOdometry odom;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> sign(-1, 1);
  std::vector<double> along_error;
  for (std::size_t k = 0; k + 1 < d.truth.size(); ++k) {
    const Pose2 tru = d.truth[k].inverse() * d.truth[k + 1];
    const double ex = sign(rng) > 0 ? 0.04 : -0.04, ey = sign(rng) > 0 ? 0.03 : -0.03;
    odom.increments.push_back(Pose2(tru.x + ex, tru.y + ey, tru.theta + degToRad(0.5)));
    odom.measured.push_back(true);
    along_error.push_back(ex);
  }
  const IntegrationResult r = integrate(d.maps, odom, corridorOptions(true));
  for (std::size_t k = 1; k < d.truth.size(); ++k) {
    const StepCheck c = check(d, r, k);
    EXPECT_LT(std::abs(c.across), 0.01) << "step " << k << ": across the corridor the walls decide";
    EXPECT_LT(std::abs(c.theta), degToRad(0.2)) << "step " << k;
    // Along: the odometry's error, not a slide to wherever the refinement stopped.
    EXPECT_LT(std::abs(c.along), std::abs(along_error[k - 1]) + 0.01) << "step " << k;
    // And not claimed as known: the returns fix nothing along the corridor.
    EXPECT_GE(c.sigma_along, 3 * std::abs(c.along)) << "step " << k << ": a confident wrong step";
    EXPECT_LT(c.sigma_across, 0.02) << "step " << k << ": the walls fix the across direction";
  }
}

TEST(IntegrationCorridor, WithoutOdometryNoStepIsConfidentlyWrong) {
  const Drive d = drive();
  const IntegrationResult r = integrate(d.maps, ScanOdometry{}, corridorOptions(false));
  ASSERT_EQ(r.poses.size(), d.truth.size());
  for (std::size_t k = 1; k < d.truth.size(); ++k) {
    const StepCheck c = check(d, r, k);
    EXPECT_LT(std::abs(c.across), 0.01) << "step " << k;
    EXPECT_LT(std::abs(c.theta), degToRad(0.2)) << "step " << k;
    // The error along the corridor (the first step has no last motion to go by) must lie within
    // three of the step's claimed standard deviations.
    EXPECT_GE(c.sigma_along, std::abs(c.along) / 3) << "step " << k << ": a confident wrong step";
    EXPECT_LT(c.sigma_across, 0.02) << "step " << k;
  }
}

}  // namespace
}  // namespace selfloc
