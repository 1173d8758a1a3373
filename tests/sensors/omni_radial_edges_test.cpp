// Radial edge detection on rendered images (sensors/sim/omni_render) through both mirrors, scored as
// CAMERA.md section 2 scores `omni edges`; a sensor with other intrinsics; the blind ring; bad input.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/error.h"
#include "sensors/omni/edge_scoring.h"
#include "sensors/omni/radial_edges.h"
#include "sensors/sim/omni_render.h"

namespace selfloc::omni {
namespace {

EdgeScore scoreFrames(const OmniSensor& sensor, int frames, std::uint64_t seed) {
  const sim::OmniPlan plan = sim::twoRoomOmniPlan();
  const RadialEdgeDetector detector(sensor);
  EdgeScore total;
  for (const Pose2& pose : sim::randomFreePoses(plan, frames, seed)) {
    const sim::OmniFrame f = sim::renderOmniFrame(plan, sensor, pose, {}, seed + 17);
    total.add(scoreEdges(detector.detect(f.image), f.edges));
  }
  return total;
}

void expectAcceptance(const EdgeScore& s) {
  EXPECT_GT(s.eligible, 15);
  EXPECT_GE(s.recall(), 0.80);
  EXPECT_GE(s.precision(), 0.50);
  EXPECT_LE(s.medianAzimuthErrorDeg(), 0.5);
  ASSERT_GT(s.eligible_distance_rel_errors.size(), 5u);
  EXPECT_LE(s.medianEligibleDistanceRelError(), 0.01);
}

TEST(OmniRadialEdges, ConeMirrorMeetsTheAcceptanceOnRenderedFrames) {
  const EdgeScore s = scoreFrames(exampleConeSensor(), 3, 101);
  expectAcceptance(s);
}

TEST(OmniRadialEdges, MultipartMirrorMeetsTheAcceptanceOnRenderedFrames) {
  const EdgeScore s = scoreFrames(exampleMultipartSensor(), 3, 202);
  expectAcceptance(s);
}

// CAMERA.md section 2's example file for the multipart mirror, as written there (f = 240 px: the sphere
// images the floor from the plate's edge at about 87 px to 2.0 m at 128 px, 2-4 % of distance per px).
const char* kContractMultipartYaml = R"(model: multipart
image_width: 640
image_height: 480
camera:
  focal_px: 240.0
  u0_px: 321.7
  v0_px: 238.4
  pinhole_height_m: 0.55
multipart:
  sphere_radius_m: 0.05
  sphere_center_height_m: 0.082329
  cone_half_angle_deg: 66.3982
  junction_radius_m: 0.019312
  cone_apex_height_m: 0.027771156
  rim_radius_m: 0.031807
)";

TEST(OmniRadialEdges, TheContractsExampleMultipartFileMeetsTheAcceptance) {
  const OmniSensor sensor = parseMirrorYaml(kContractMultipartYaml);
  ASSERT_FALSE(sensor.isCone());
  EXPECT_NEAR(*junctionImageRadius(sensor), 128.0, 0.5);
  const EdgeScore s = scoreFrames(sensor, 3, 505);
  expectAcceptance(s);
}

TEST(OmniRadialEdges, AnotherCameraAndImageSizeNeedNoRetuning) {
  OmniSensor s = exampleConeSensor();
  s.camera.image_width = 720;
  s.camera.image_height = 560;
  s.camera.focal_px = 265.0;
  s.camera.u0_px = 352.3;
  s.camera.v0_px = 284.9;
  s.camera.pinhole_height_m = 0.62;
  ConeMirror m;
  m.half_angle_rad = degToRad(62.0);
  m.apex_height_m = 0.05;
  m.rim_radius_m = 0.08;
  s.mirror = m;
  const EdgeScore score = scoreFrames(s, 2, 303);
  EXPECT_GE(score.recall(), 0.80);
  EXPECT_GE(score.precision(), 0.50);
  EXPECT_LE(score.medianAzimuthErrorDeg(), 0.5);
}

TEST(OmniRadialEdges, AMirrorCutByTheImageFrameStillYieldsItsEdges) {
  OmniSensor s = exampleConeSensor();
  s.camera.v0_px = 212.0;  // the rim's image (229 px) runs 17 px past the top of the frame
  s.camera.u0_px = 300.0;
  const EdgeScore score = scoreFrames(s, 2, 404);
  EXPECT_GE(score.recall(), 0.80);
  EXPECT_GE(score.precision(), 0.50);
  EXPECT_LE(score.medianAzimuthErrorDeg(), 0.5);
}

TEST(OmniRadialEdges, AnEdgeInTheBlindRingHasNoDistance) {
  // A pillar whose near corner stands 2.1 m from the robot: the multipart mirror sees that corner only
  // on its cone part, which images the floor from 2.25 m, so the contact is not imaged.
  sim::OmniPlan plan = sim::parseOmniPlan(
      "ceiling 2.6 215\nfloor 95\nwall -6 -6 6 -6 150\nwall 6 -6 6 6 180\nwall 6 6 -6 6 165\nwall -6 6 -6 -6 200\n"
      "block 2.1 -0.2 2.5 0.2 60\n");
  const OmniSensor sensor = exampleMultipartSensor();
  const sim::OmniFrame f = sim::renderOmniFrame(plan, sensor, Pose2(0.0, -0.2 + 1e-3, 0.0), {}, 3);
  const RadialEdgeDetector detector(sensor);
  const auto edges = detector.detect(f.image);
  int checked = 0;
  for (const auto& t : f.edges) {
    if (t.distance_m < 2.0 || t.distance_m > 2.25) continue;
    EXPECT_FALSE(t.contact_imaged);
    for (const auto& e : edges)
      if (std::abs(wrapAngle(e.azimuth_rad - t.azimuth_rad)) < degToRad(1.0)) {
        EXPECT_FALSE(e.distance_m.has_value()) << *e.distance_m;
        ++checked;
      }
  }
  EXPECT_GE(checked, 1);
}

TEST(OmniRadialEdges, BadInputIsAClearError) {
  const RadialEdgeDetector detector(exampleConeSensor());
  EXPECT_THROW(detector.detect(cv::Mat(480, 641, CV_8UC3, cv::Scalar::all(0))), InvalidArgument);
  EXPECT_THROW(detector.detect(cv::Mat(480, 640, CV_32FC1, cv::Scalar::all(0))), InvalidArgument);
  // A blank image has no edges.
  EXPECT_TRUE(detector.detect(cv::Mat(480, 640, CV_8UC3, cv::Scalar::all(90))).empty());
  RadialEdgeOptions bad;
  bad.min_run_px = 0.0;
  EXPECT_THROW(RadialEdgeDetector(exampleConeSensor(), bad), InvalidArgument);
}

}  // namespace
}  // namespace selfloc::omni
