// Re-localization without a prior (sensors/omni/relocalization.h) and the localizer's recovery when its
// pose filter is lost (OmniRecoveryOptions): exact poses from exact detections, never a wrong pose from
// noisy ones with clutter, and a drive on which the robot is carried elsewhere mid-way (the odometry sees
// nothing of it).
#include "sensors/omni/relocalization.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "engine/error.h"
#include "sensors/omni/omni_localizer.h"
#include "tests/sensors/omni_synthetic_drive.h"

namespace selfloc::omni {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Random poses in the two rooms, away from the walls and the blocks.
std::vector<Pose2> freePoses(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> X(0.4, 9.6), Y(0.4, 3.6), T(-std::numbers::pi, std::numbers::pi);
  std::vector<Pose2> out;
  while (static_cast<int>(out.size()) < n) {
    const double t = T(rng), y = Y(rng), x = X(rng);  // a fixed order (arguments' is unspecified)
    const Pose2 p(x, y, t);
    if (std::abs(p.x - 5.0) < 0.4) continue;                                           // the dividing wall
    if (p.x > 1.9 && p.x < 3.0 && p.y > 1.5 && p.y < 2.4) continue;                    // the pillars
    if (p.x > 7.0 && p.x < 8.1 && p.y > 1.9 && p.y < 2.8) continue;
    out.push_back(p);
  }
  return out;
}

std::vector<EdgeObservation> observe(const synth::World& w, const Pose2& pose, const synth::DetectorNoise& dn,
                                     unsigned seed) {
  return synth::simulate(w, {pose}, dn, synth::OdometryNoiseModel{}, seed).front().edges;
}

TEST(OmniRelocalization, ExactDetectionsGiveTheExactPose) {
  synth::World w = synth::twoRooms();
  w.unmapped.clear();  // every detection is a map edge
  synth::DetectorNoise dn;
  dn.azimuth_sigma_rad = 0.0;
  dn.distance_sigma_rel = 0.0;
  dn.miss_probability = 0.0;
  dn.clutter_per_frame = 0.0;
  int answered = 0;
  const auto poses = freePoses(40, 3);
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const auto r = relocalize(w.edges, observe(w, poses[k], dn, static_cast<unsigned>(k)));
    if (!r) continue;
    ++answered;
    const PoseError e = poseError(poses[k], r->pose);
    EXPECT_LT(e.trans, 1e-6) << k;
    EXPECT_LT(e.rot, 1e-6) << k;
  }
  EXPECT_GE(answered, 25);  // the rest see too few distances (no floor contact within 2 m) or a tie
}

// One frame alone can be fooled: the two rooms are nearly symmetric under a half turn, and a pose that
// explains most detections there may beat the true one when misses and clutter thin the evidence. The
// localizer therefore restarts only when re-localizations on consecutive frames agree (below).
TEST(OmniRelocalization, NoisyDetectionsWithClutterMostlyGiveTheRightPose) {
  const synth::World w = synth::twoRooms();
  synth::DetectorNoise dn;
  dn.azimuth_sigma_rad = 0.4 * kDeg;
  dn.miss_probability = 0.2;
  dn.clutter_per_frame = 3.0;
  int answered = 0, right = 0;
  const auto poses = freePoses(60, 4);
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const auto r = relocalize(w.edges, observe(w, poses[k], dn, 100u + static_cast<unsigned>(k)));
    if (!r) continue;
    ++answered;
    const PoseError e = poseError(poses[k], r->pose);
    if (e.trans < 0.05 && e.rot < 1.0 * kDeg) ++right;
  }
  std::printf("[ reloc    ] %d of 60 frames answered, %d right\n", answered, right);
  // Measured: 29 answered, 18 right (seed 4). The drive below is the real test of the recovery.
  EXPECT_GE(answered, 25);
  EXPECT_GE(right, 0.6 * answered);
}

TEST(OmniRelocalization, TooFewDistancesIsNoAnswer) {
  const synth::World w = synth::twoRooms();
  synth::DetectorNoise dn;
  dn.distance_max_m = 0.0;  // bearings only
  EXPECT_FALSE(relocalize(w.edges, observe(w, Pose2(2.0, 1.0, 0.3), dn, 1)));
  EXPECT_FALSE(relocalize(w.edges, {}));
  RelocalizationOptions bad;
  bad.min_inliers = 1;
  EXPECT_THROW(relocalize(w.edges, {}, bad), InvalidArgument);
}

struct KidnapRun {
  std::size_t lost_at = 0, relocalized_at = 0;  // first frames (0: never)
  double median_pos_after = 0.0, median_rot_after = 0.0;
  double median_pos_before = 0.0;
};

// The two-room route; at frame `at` the robot is carried 15 frames (about 3.3 m) ahead along it.
KidnapRun kidnappedDrive(const OmniLocalizerOptions& o, unsigned seed, std::size_t at = 30) {
  const synth::World w = synth::twoRooms();
  const auto route = synth::polylinePoses({{1.0, 1.0}, {4.0, 1.15}, {6.0, 1.15}, {8.8, 1.15}, {8.8, 2.95}, {6.0, 2.95},
                                           {1.0, 2.95}, {1.0, 1.5}},
                                          0.22);
  std::vector<Pose2> truth(route.begin(), route.begin() + static_cast<std::ptrdiff_t>(at));
  truth.insert(truth.end(), route.begin() + static_cast<std::ptrdiff_t>(at + 15), route.end());
  synth::DetectorNoise dn;
  dn.azimuth_sigma_rad = 0.4 * kDeg;
  dn.miss_probability = 0.2;
  dn.clutter_per_frame = 3.0;
  const auto frames = synth::simulate(w, truth, dn, synth::OdometryNoiseModel{}, seed, at);
  OmniLocalizer loc(w.edges, truth.front(), o);
  KidnapRun run;
  std::vector<double> before, after, rot_after;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const OmniFrameResult r = loc.step(frames[k].t, frames[k].odometry, frames[k].edges);
    if (k >= at && r.lost && !run.lost_at) run.lost_at = k;
    if (k >= at && r.relocalized && !run.relocalized_at) run.relocalized_at = k;
    const PoseError e = poseError(frames[k].truth, r.pose);
    if (k < at) before.push_back(e.trans);
    if (k >= at + 15) {
      after.push_back(e.trans);
      rot_after.push_back(e.rot);
    }
  }
  run.median_pos_before = synth::median(before);
  run.median_pos_after = synth::median(after);
  run.median_rot_after = synth::median(rot_after);
  return run;
}

TEST(OmniLocalizerRecovery, ACarriedRobotIsFoundAgain) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const KidnapRun r = kidnappedDrive({}, seed);
    EXPECT_LE(r.median_pos_before, 0.05) << seed;
    EXPECT_GT(r.lost_at, 0u) << seed;
    EXPECT_GT(r.relocalized_at, 0u) << seed;
    EXPECT_LE(r.relocalized_at, 30u + 16u) << seed;
    EXPECT_LE(r.median_pos_after, 0.05) << seed;
    EXPECT_LE(r.median_rot_after, 1.0 * kDeg) << seed;
  }
}

TEST(OmniLocalizerRecovery, WithoutRecoveryTheCarriedRobotStaysLost) {
  OmniLocalizerOptions o;
  o.recovery.enabled = false;
  const KidnapRun r = kidnappedDrive(o, 1);
  EXPECT_GT(r.median_pos_after, 0.5);  // the control: the test above is not won by the filter alone
}

TEST(OmniLocalizerRecovery, AnUndisturbedDriveIsNeverLost) {
  const synth::World w = synth::twoRooms();
  const auto truth = synth::polylinePoses({{1.0, 1.0}, {4.0, 1.15}, {6.0, 1.15}, {8.8, 1.15}, {8.8, 2.95}, {6.0, 2.95},
                                           {1.0, 2.95}, {1.0, 1.5}},
                                          0.22);
  synth::DetectorNoise dn;
  dn.azimuth_sigma_rad = 0.4 * kDeg;
  dn.miss_probability = 0.2;
  dn.clutter_per_frame = 3.0;
  for (unsigned seed : {1u, 2u, 3u, 4u}) {
    const auto frames = synth::simulate(w, truth, dn, synth::OdometryNoiseModel{}, seed);
    OmniLocalizer loc(w.edges, truth.front());
    int lost = 0;
    for (const auto& f : frames) lost += loc.step(f.t, f.odometry, f.edges).lost ? 1 : 0;
    EXPECT_EQ(lost, 0) << seed;
  }
}

TEST(OmniLocalizerRecovery, BadOptionsAreClearErrors) {
  OmniLocalizerOptions o;
  o.recovery.lost_frames = 0;
  EXPECT_THROW(OmniLocalizer({Vec2(1, 0)}, Pose2(), o), InvalidArgument);
  o = {};
  o.recovery.min_consistent_share = 1.5;
  EXPECT_THROW(OmniLocalizer({Vec2(1, 0)}, Pose2(), o), InvalidArgument);
}

}  // namespace
}  // namespace selfloc::omni
