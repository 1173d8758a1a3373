// Self-localization on tracked radial edges (sensors/omni/omni_localizer.h) on synthetic drives: true
// azimuths with noise, misses, clutter and edges that are not in the map, and odometry with scale error
// and yaw drift.
#include "sensors/omni/omni_localizer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/error.h"
#include "tests/sensors/omni_synthetic_drive.h"

namespace selfloc::omni {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct DriveErrors {
  double median_pos = 0.0, median_rot = 0.0, max_pos = 0.0;
  double odometry_final_pos = 0.0;
  double mean_used = 0.0;
};

std::vector<Pose2> twoRoomRoute() {
  return synth::polylinePoses({{1.0, 1.0}, {4.0, 1.15}, {6.0, 1.15}, {8.8, 1.15}, {8.8, 2.95}, {6.0, 2.95},
                               {1.0, 2.95}, {1.0, 1.5}},
                              0.22);
}

DriveErrors drive(const synth::DetectorNoise& dn, const OmniLocalizerOptions& o, unsigned seed) {
  const synth::World w = synth::twoRooms();
  const auto truth = twoRoomRoute();
  const auto frames = synth::simulate(w, truth, dn, synth::OdometryNoiseModel{}, seed);
  OmniLocalizer loc(w.edges, truth.front(), o);
  std::vector<double> pos, rot;
  DriveErrors e;
  for (const auto& f : frames) {
    const OmniFrameResult r = loc.step(f.t, f.odometry, f.edges);
    const PoseError pe = poseError(f.truth, r.pose);
    pos.push_back(pe.trans);
    rot.push_back(pe.rot);
    e.max_pos = std::max(e.max_pos, pe.trans);
    e.mean_used += static_cast<double>(r.used) / static_cast<double>(frames.size());
  }
  e.median_pos = synth::median(pos);
  e.median_rot = synth::median(rot);
  e.odometry_final_pos = poseError(frames.back().truth, truth.front() * frames.back().odometry).trans;
  return e;
}

TEST(OmniLocalizer, TwoRoomDriveWithClutterAndMissesStaysWithinTargets) {
  ASSERT_GE(twoRoomRoute().size(), 75u);
  synth::DetectorNoise dn;
  dn.azimuth_sigma_rad = 0.4 * kDeg;
  dn.miss_probability = 0.2;
  dn.clutter_per_frame = 3.0;
  for (unsigned seed : {1u, 2u, 3u, 4u}) {
    const DriveErrors e = drive(dn, {}, seed);
    EXPECT_LE(e.median_pos, 0.05) << seed;
    EXPECT_LE(e.median_rot, 1.0 * kDeg) << seed;
    EXPECT_LE(e.max_pos, 0.25) << seed;
    // Dead reckoning alone ends far off: the edges did the work.
    EXPECT_GT(e.odometry_final_pos, 0.3) << seed;
    EXPECT_GT(e.mean_used, 3.0) << seed;
  }
}

TEST(OmniLocalizer, BearingsAloneAlsoLocalize) {
  synth::DetectorNoise dn;
  dn.distance_max_m = 0.0;  // no floor contact anywhere
  OmniLocalizerOptions o;
  o.use_distance = false;
  for (unsigned seed : {5u, 6u}) {
    const DriveErrors e = drive(dn, o, seed);
    EXPECT_LE(e.median_pos, 0.05) << seed;
    EXPECT_LE(e.median_rot, 1.0 * kDeg) << seed;
  }
}

TEST(OmniLocalizer, HeavyClutterDoesNotPullItAway) {
  synth::DetectorNoise dn;
  dn.clutter_per_frame = 10.0;
  dn.miss_probability = 0.35;
  const DriveErrors e = drive(dn, {}, 9);
  EXPECT_LE(e.median_pos, 0.08);
  EXPECT_LE(e.median_rot, 1.5 * kDeg);
}

TEST(OmniLocalizer, BadInputIsAClearError) {
  EXPECT_THROW(OmniLocalizer({}, Pose2()), InvalidArgument);
  EXPECT_THROW(OmniLocalizer({Vec2(NAN, 0)}, Pose2()), InvalidArgument);
  OmniLocalizerOptions o;
  o.bearing_sigma_rad = 0.0;
  EXPECT_THROW(OmniLocalizer({Vec2(1, 0)}, Pose2(), o), InvalidArgument);
}

}  // namespace
}  // namespace selfloc::omni
