// The radial-edge tracker (sensors/omni/edge_tracker.h): the per-track Kalman filter against the
// geometry of eqs. 13-17 and numerical Jacobians, and identities kept along a drive past door frames.
#include "sensors/omni/edge_tracker.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <map>
#include <numbers>
#include <random>

#include "engine/error.h"
#include "tests/sensors/omni_synthetic_drive.h"

namespace selfloc::omni {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(OmniTrackFilter, PredictionFollowsTheArctangentCurveWithoutRotation) {
  // Eq. 17: the edge at (X1, Y1), the robot driving straight along x: tan q = Y1 / (X1 - s).
  const double X1 = 3.0, Y1 = 1.5;
  EdgeTrackerOptions o;
  o.max_inverse_distance_per_m = 100.0;
  EdgeObservation z{std::atan2(Y1, X1), std::hypot(X1, Y1)};
  TrackState s = initTrack(z, o);
  const Eigen::Matrix3d Q = Eigen::Matrix3d::Zero();
  for (int k = 1; k <= 25; ++k) {  // passes the edge abeam at s = 3 and leaves it behind
    s = predictTrack(s, Pose2(0.2, 0.0, 0.0), Q, o);
    const double sx = 0.2 * k;
    EXPECT_NEAR(s.x(0), std::atan2(Y1, X1 - sx), 1e-12) << k;
    EXPECT_NEAR(1.0 / s.x(1), std::hypot(X1 - sx, Y1), 1e-12) << k;
  }
}

TEST(OmniTrackFilter, PredictionWithRotationIsTheEdgeSeenFromTheNewPose) {
  EdgeTrackerOptions o;
  const Vec2 P(-1.2, 2.0);
  TrackState s = initTrack({std::atan2(P.y(), P.x()), P.norm()}, o);
  const Pose2 u(0.3, -0.1, 0.6);
  s = predictTrack(s, u, Eigen::Matrix3d::Zero(), o);
  const Vec2 q = u.inverse().apply(P);
  EXPECT_NEAR(s.x(0), std::atan2(q.y(), q.x()), 1e-12);
  EXPECT_NEAR(s.x(1), 1.0 / q.norm(), 1e-12);
}

TEST(OmniTrackFilter, PredictionCovarianceMatchesNumericalJacobians) {
  EdgeTrackerOptions o;
  o.azimuth_process_sigma_rad = 0.0;
  TrackState s;
  s.x = {0.8, 0.4};
  s.P << 1e-4, 2e-5, 2e-5, 0.01;
  const Pose2 u(0.25, 0.05, -0.15);
  Eigen::Matrix3d Q = Eigen::Vector3d(1e-4, 2e-4, 3e-4).asDiagonal();
  const TrackState p = predictTrack(s, u, Q, o);
  auto f = [&](const Eigen::Vector2d& x, const Eigen::Vector3d& uu) {
    TrackState t;
    t.x = x;
    return predictTrack(t, Pose2(uu.x(), uu.y(), uu.z()), Eigen::Matrix3d::Zero(), o).x;
  };
  const Eigen::Vector3d u0(u.x, u.y, u.theta);
  Eigen::Matrix2d F;
  Eigen::Matrix<double, 2, 3> G;
  const double h = 1e-6;
  for (int k = 0; k < 2; ++k) {
    Eigen::Vector2d d = Eigen::Vector2d::Zero();
    d(k) = h;
    F.col(k) = (f(s.x + d, u0) - f(s.x - d, u0)) / (2 * h);
  }
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    d(k) = h;
    G.col(k) = (f(s.x, u0 + d) - f(s.x, u0 - d)) / (2 * h);
  }
  const Eigen::Matrix2d expect = F * s.P * F.transpose() + G * Q * G.transpose();
  EXPECT_LT((p.P - expect).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(OmniTrackFilter, AzimuthsAloneTriangulateTheDistance) {
  // No floor contact: the inverse distance starts as a guess and the arctangent curve's bend fixes it.
  EdgeTrackerOptions o;
  const Vec2 P(1.0, 1.6);
  std::mt19937 rng(5);
  std::normal_distribution<double> N(0.0, 0.3 * kDeg);
  Pose2 robot;
  TrackState s = initTrack({std::atan2(P.y(), P.x()), std::nullopt}, o);
  const Pose2 u(0.1, 0.0, 0.02);
  for (int k = 0; k < 20; ++k) {
    s = predictTrack(s, u, incrementCovariance(u, o.odometry), o);
    robot = robot * u;
    const Vec2 q = robot.inverse().apply(P);
    const TrackInnovation in = trackInnovation(s, {std::atan2(q.y(), q.x()) + N(rng), std::nullopt}, o);
    ASSERT_EQ(in.dof(), 1);
    s = updateTrack(s, in, o);
  }
  const double truth = robot.inverse().apply(P).norm();
  EXPECT_NEAR(1.0 / s.x(1), truth, 0.05 * truth);
  EXPECT_LT(std::sqrt(s.P(1, 1)), 0.1 * s.x(1));
}

TEST(OmniTrackFilter, DistanceMeasurementEntersAsInverseDistance) {
  EdgeTrackerOptions o;
  TrackState s;
  s.x = {0.1, 0.5};
  s.P = Eigen::Vector2d(1e-4, 0.04).asDiagonal();
  const TrackInnovation in = trackInnovation(s, {0.12, 1.6}, o);
  ASSERT_EQ(in.dof(), 2);
  EXPECT_NEAR(in.nu(1), 1.0 / 1.6 - 0.5, 1e-15);
  const double sd = o.distance_sigma_floor_m + o.distance_sigma_rel * 1.6;
  EXPECT_NEAR(in.R(1, 1), std::pow(sd / (1.6 * 1.6), 2), 1e-15);
  const TrackState u = updateTrack(s, in, o);
  // Independent: the information form for H = I.
  const Eigen::Matrix2d R = in.R;
  const Eigen::Matrix2d Pp = (s.P.inverse() + R.inverse()).inverse();
  const Eigen::Vector2d xp = s.x + Pp * R.inverse() * Eigen::Vector2d(in.nu);
  EXPECT_LT((u.P - Pp).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((u.x - xp).cwiseAbs().maxCoeff(), 1e-12);
}

// Drives past the door frames and checks that each edge keeps one track and each track one edge.
struct IdentityStats {
  double edge_purity = 0.0;   // detections of an edge that went to its majority track
  double track_purity = 0.0;  // hits of a long track that came from its majority edge
  int edges = 0, tracks = 0;
  double mean_tracks_per_edge = 0.0;
};

IdentityStats driveDoorRow(const synth::DetectorNoise& dn, unsigned seed) {
  const synth::World w = synth::doorRow();
  const auto truth = synth::polylinePoses({{-1.5, 0.0}, {12.5, 0.0}}, 0.16);
  const auto frames = synth::simulate(w, truth, dn, synth::OdometryNoiseModel{}, seed);
  EdgeTracker tracker;
  std::map<int, std::map<int, int>> by_edge, by_track;  // edge -> track -> count, track -> edge -> count
  for (std::size_t k = 0; k < frames.size(); ++k) {
    tracker.step(k, frames[k].t, frames[k].odometry, frames[k].edges);
    const auto& a = tracker.assignment();
    for (std::size_t j = 0; j < a.size(); ++j) {
      const int e = frames[k].truth_edge[j];
      if (a[j] < 0) continue;
      if (e >= 0) by_edge[e][a[j]]++;
      by_track[a[j]][e]++;
    }
  }
  IdentityStats st;
  int major = 0, total = 0, ntracks = 0;
  for (const auto& [e, m] : by_edge) {
    int sum = 0, best = 0, longtracks = 0;
    for (const auto& [t, c] : m) {
      sum += c;
      best = std::max(best, c);
      longtracks += c >= 3;
    }
    if (sum < 8) continue;
    ++st.edges;
    major += best;
    total += sum;
    ntracks += longtracks;
  }
  st.edge_purity = double(major) / std::max(1, total);
  st.mean_tracks_per_edge = double(ntracks) / std::max(1, st.edges);
  major = total = 0;
  for (const auto& [t, m] : by_track) {
    int sum = 0, best = 0;
    for (const auto& [e, c] : m) {
      sum += c;
      if (e >= 0) best = std::max(best, c);
    }
    if (sum < 8) continue;
    ++st.tracks;
    major += best;
    total += sum;
  }
  st.track_purity = double(major) / std::max(1, total);
  return st;
}

TEST(OmniTracker, KeepsIdentitiesThroughADrivePastARowOfDoorFrames) {
  synth::DetectorNoise dn;
  dn.azimuth_sigma_rad = 0.3 * kDeg;
  dn.miss_probability = 0.1;
  dn.clutter_per_frame = 1.5;
  dn.max_range_m = 4.5;  // farther, neighbouring frames come within 1.5 deg: one radial line
  for (unsigned seed : {1u, 2u, 3u}) {
    const IdentityStats st = driveDoorRow(dn, seed);
    EXPECT_GE(st.edges, 15) << seed;  // of the 16 frames
    EXPECT_GE(st.edge_purity, 0.93) << seed;
    EXPECT_GE(st.track_purity, 0.93) << seed;
    EXPECT_LE(st.mean_tracks_per_edge, 1.5) << seed;
  }
}

TEST(OmniTracker, BirthsConfirmationsAndDeaths) {
  EdgeTrackerOptions o;
  o.confirm_hits = 3;
  o.max_misses = 2;
  o.keep_finished = true;
  EdgeTracker t(o);
  const std::vector<EdgeObservation> one = {{0.5, 2.0}};
  t.step(0, 0.0, Pose2(), one);
  ASSERT_EQ(t.tracks().size(), 1u);
  EXPECT_FALSE(t.tracks()[0].confirmed);
  t.step(1, 0.1, Pose2(), one);
  t.step(2, 0.2, Pose2(), one);
  ASSERT_EQ(t.tracks().size(), 1u);
  EXPECT_TRUE(t.tracks()[0].confirmed);
  EXPECT_EQ(t.tracks()[0].history.size(), 3u);
  // A clutter detection far from the track starts a tentative track that dies at its first miss.
  t.step(3, 0.3, Pose2(), {{0.5, 2.0}, {-2.0, std::nullopt}});
  EXPECT_EQ(t.tracks().size(), 2u);
  t.step(4, 0.4, Pose2(), one);
  EXPECT_EQ(t.tracks().size(), 1u);
  // Two misses end the confirmed track; it is kept with its history.
  t.step(5, 0.5, Pose2(), {});
  EXPECT_EQ(t.tracks().size(), 1u);
  t.step(6, 0.6, Pose2(), {});
  EXPECT_TRUE(t.tracks().empty());
  ASSERT_EQ(t.finished().size(), 1u);
  EXPECT_EQ(t.finished()[0].history.size(), 5u);
  o.confirm_hits = 0;
  EXPECT_THROW(EdgeTracker{o}, InvalidArgument);
}

TEST(OmniTracker, BrokenDetectionsAreIgnored) {
  EdgeTracker t;
  t.step(0, 0.0, Pose2(), {{0.5, 2.0}, {NAN, 1.0}, {-1.0, NAN}, {2.0, -3.0}});
  ASSERT_EQ(t.assignment().size(), 4u);
  EXPECT_EQ(t.assignment()[1], -1);
  EXPECT_EQ(t.tracks().size(), 3u);
  for (const auto& tr : t.tracks()) EXPECT_TRUE(tr.state.x.allFinite() && tr.state.P.allFinite());
  t.step(1, 0.1, Pose2(0.1, 0, 0), {{0.5, 2.0}, {NAN, NAN}});
  for (const auto& tr : t.tracks()) EXPECT_TRUE(tr.state.x.allFinite() && tr.state.P.allFinite());
}

}  // namespace
}  // namespace selfloc::omni
