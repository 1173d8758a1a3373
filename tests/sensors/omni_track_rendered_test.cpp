// `omni localize`'s pipeline on rendered drives: the two-room plan of the omni renderer
// (sensors/sim/omni_render.h), a drive of about 80 frames through both rooms and both doors, each frame
// rendered through the mirror, its radial edges detected (sensors/omni/radial_edges.h), tracked and
// localized against the plan's vertical edges with noisy odometry. Errors against the rendering pose.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "sensors/omni/mirror_model.h"
#include "sensors/omni/omni_localizer.h"
#include "sensors/omni/radial_edges.h"
#include "sensors/sim/omni_plan.h"
#include "sensors/sim/omni_render.h"
#include "tests/sensors/omni_synthetic_drive.h"

namespace selfloc::omni {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Rendering is most of this test's time (about 0.1 s of CPU a frame); under the sanitizers, which slow it
// several times, the drive stops after its first frames (leaving the first room) so the unit pass stays
// short.
#if defined(__SANITIZE_ADDRESS__)
constexpr std::size_t kMaxFrames = 16;
#else
constexpr std::size_t kMaxFrames = 1000;
#endif

struct RenderedDriveResult {
  double median_pos_m = 0.0, median_rot_deg = 0.0, max_pos_m = 0.0;
  double odometry_final_pos_m = 0.0;
  double detect_ms = 0.0, track_ms = 0.0;
  std::size_t frames = 0;
};

RenderedDriveResult renderedDrive(const OmniSensor& sensor, unsigned seed) {
  const sim::OmniPlan plan = sim::twoRoomOmniPlan();
  std::vector<Vec2> landmarks;
  for (const auto& e : plan.verticalEdges()) landmarks.push_back(e.xy);
  auto truth = synth::polylinePoses(plan.waypoints, 0.225);
  if (truth.size() > kMaxFrames) truth.resize(kMaxFrames);
  // Odometry: the true increments with a scale error, yaw drift and random noise.
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  std::vector<Pose2> odo{Pose2()};
  for (std::size_t k = 1; k < truth.size(); ++k) {
    const Pose2 inc = relativePose(truth[k - 1], truth[k]);
    const double len = std::hypot(inc.x, inc.y);
    const double n_theta = N(rng), n_y = N(rng), n_x = N(rng);  // a fixed order (arguments' is unspecified)
    odo.push_back(odo.back() * Pose2(inc.x * 1.03 + 0.01 * len * n_x, inc.y * 1.03 + 0.01 * len * n_y,
                                     inc.theta + 0.02 * len + 0.002 * n_theta));
  }
  RadialEdgeDetector det(sensor);
  OmniLocalizer loc(landmarks, truth.front());
  std::vector<double> pos, rot;
  RenderedDriveResult r;
  using Clock = std::chrono::steady_clock;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    sim::OmniRenderOptions ro;
    ro.supersample = 2;
    const sim::OmniFrame f = sim::renderOmniFrame(plan, sensor, truth[k], ro, seed * 1000 + k);
    const auto t0 = Clock::now();
    const auto edges = det.detect(f.image);
    const auto t1 = Clock::now();
    std::vector<EdgeObservation> z;
    for (const auto& e : edges) z.push_back({e.azimuth_rad, e.distance_m, e.strength});
    const OmniFrameResult res = loc.step(0.5 * k, odo[k], z);
    const auto t2 = Clock::now();
    r.detect_ms += std::chrono::duration<double, std::milli>(t1 - t0).count();
    r.track_ms += std::chrono::duration<double, std::milli>(t2 - t1).count();
    const PoseError e = poseError(truth[k], res.pose);
    pos.push_back(e.trans);
    rot.push_back(e.rot / kDeg);
    r.max_pos_m = std::max(r.max_pos_m, e.trans);
  }
  r.frames = truth.size();
  r.detect_ms /= r.frames;
  r.track_ms /= r.frames;
  r.median_pos_m = synth::median(pos);
  r.median_rot_deg = synth::median(rot);
  r.odometry_final_pos_m = poseError(truth.back(), truth.front() * odo.back()).trans;
  return r;
}

void expectWithinTargets(const char* name, const RenderedDriveResult& r) {
  std::printf("[ rendered ] %s: %zu frames, median position %.4f m, median heading %.3f deg, max position %.3f m, "
              "odometry alone ends %.3f m off; detection %.2f ms/frame, tracking+EKF %.3f ms/frame\n",
              name, r.frames, r.median_pos_m, r.median_rot_deg, r.max_pos_m, r.odometry_final_pos_m, r.detect_ms,
              r.track_ms);
  EXPECT_GE(r.frames, std::min<std::size_t>(kMaxFrames, 75));
  EXPECT_LE(r.median_pos_m, 0.05) << name;
  EXPECT_LE(r.median_rot_deg, 1.0) << name;
  EXPECT_GT(r.odometry_final_pos_m, 2.0 * r.median_pos_m) << name;
}

TEST(OmniRenderedDrive, ConeMirrorWithinTargets) { expectWithinTargets("cone", renderedDrive(exampleConeSensor(), 1)); }

TEST(OmniRenderedDrive, MultipartMirrorWithinTargets) {
  expectWithinTargets("multipart", renderedDrive(exampleMultipartSensor(), 2));
}

}  // namespace
}  // namespace selfloc::omni
