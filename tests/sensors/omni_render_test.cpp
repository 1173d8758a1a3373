// The omni renderer and its plan: the truth of the edges against plain geometry, the rendered pixels
// against the mirror model, the plan format's errors, the drive's odometry.
#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "engine/error.h"
#include "sensors/omni/mirror_model.h"
#include "sensors/sim/omni_drive.h"
#include "sensors/sim/omni_plan.h"
#include "sensors/sim/omni_render.h"

namespace selfloc::sim {
namespace {

TEST(OmniPlan, TheTwoRoomPlansVerticalEdges) {
  const OmniPlan plan = twoRoomOmniPlan();
  const auto edges = plan.verticalEdges();
  // 4 room corners, 12 corners of the dividing wall's pieces, 8 of the pillars, 4 of the cupboard of which
  // one is a room corner.
  EXPECT_EQ(edges.size(), 27u);
  int door_frames = 0;
  for (const auto& e : edges) door_frames += std::abs(e.top_m - 2.0) < 1e-9;
  EXPECT_EQ(door_frames, 8);  // the jambs end under the lintels
  EXPECT_EQ(parseOmniPlan(formatOmniPlan(plan)).verticalEdges().size(), 27u);
}

TEST(OmniPlan, ParseErrorsNameTheLine) {
  try {
    parseOmniPlan("wall 0 0 1 0 100\nblock 2 2 1 3 100\n", "p.txt");
    ADD_FAILURE();
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 2u);
  }
  EXPECT_THROW(parseOmniPlan("wall 0 0 1 0\n"), ParseError);
  EXPECT_THROW(parseOmniPlan("wall 0 0 1 0 300\n"), ParseError);
  EXPECT_THROW(parseOmniPlan("door 0 0 1 0 100\n"), ParseError);
  EXPECT_THROW(parseOmniPlan("# nothing\n"), ParseError);
  EXPECT_THROW(parseOmniPlan("wall 0 0 1 0 nan\n"), ParseError);
}

TEST(OmniRender, EdgeTruthFollowsTheGeometry) {
  // One square room 6 x 6 m, the robot off-centre and turned.
  const OmniPlan plan = parseOmniPlan(
      "ceiling 2.5 210\nfloor 90\nwall 0 0 6 0 150\nwall 6 0 6 6 230\nwall 6 6 0 6 120\nwall 0 6 0 0 200\n");
  const omni::OmniSensor sensor = omni::exampleConeSensor();
  const Pose2 pose(2.0, 2.5, 0.4);
  const OmniFrame f = renderOmniFrame(plan, sensor, pose, {}, 9);
  ASSERT_EQ(f.image.cols, 640);
  ASSERT_EQ(f.image.rows, 480);
  ASSERT_EQ(f.edges.size(), 4u);
  const Vec2 corners[4] = {{0, 0}, {6, 0}, {6, 6}, {0, 6}};
  for (const auto& t : f.edges) {
    const Vec2 q = pose.inverse().apply(corners[t.landmark]);
    EXPECT_NEAR(t.azimuth_rad, std::atan2(q.y(), q.x()), 1e-12);
    EXPECT_NEAR(t.distance_m, q.norm(), 1e-12);
    EXPECT_TRUE(t.contact_imaged);
    EXPECT_NEAR(t.contact_rho_px, *omni::floorImageRadius(sensor, q.norm()), 1e-6);
    EXPECT_NEAR(t.rho_min_px, t.contact_rho_px, 0.3);  // imaged from the floor up to the rim
    EXPECT_GT(t.rho_max_px, omni::rimImageRadius(sensor) - 0.5);
    EXPECT_GT(t.contrast, 8.0);  // walls of different greys meet at every corner
  }
  // The pixel at the image centre's side sees the floor; outside the rim the dark housing.
  const cv::Vec3b housing = f.image.at<cv::Vec3b>(5, 5);
  EXPECT_LT(housing[1], 40);
}

TEST(OmniRender, ARenderedWallBaseLiesWhereTheMirrorModelMapsTheFloor) {
  // The robot faces a dark wall 1.5 m ahead on a bright floor, without noise or texture: along the
  // forward radial line the grey level halves at the image radius of the floor at 1.5 m.
  const OmniPlan plan = parseOmniPlan("ceiling 2.5 200\nfloor 200\nwall 1.5 -5 1.5 5 40\nwall -5 -5 -5 5 40\n");
  for (const omni::OmniSensor& sensor : {omni::exampleConeSensor(), omni::exampleMultipartSensor()}) {
    OmniRenderOptions opt;
    opt.noise_sigma = 0.0;
    opt.texture_amplitude = 0.0;
    opt.shading = 0.0;
    opt.robot_radius_m = 0.05;
    const OmniFrame f = renderOmniFrame(plan, sensor, Pose2(0, 0, 0), opt, 1);
    cv::Mat grey;
    cv::cvtColor(f.image, grey, cv::COLOR_BGR2GRAY);
    const double expected = *omni::floorImageRadius(sensor, 1.5);
    // Straight up from the principal point is forward: find the half-way crossing along column u0.
    const int u = static_cast<int>(std::lround(sensor.camera.u0_px));
    double crossing = -1.0;
    for (int v = static_cast<int>(sensor.camera.v0_px) - 20; v > 0; --v) {
      const double a = grey.at<std::uint8_t>(v + 1, u), b = grey.at<std::uint8_t>(v, u);
      const double mid = 0.5 * (200 + 40 * 1.0);
      if (a >= mid && b < mid) {
        const double vv = v + 1 - (a - mid) / (a - b);  // linear crossing from row v + 1 to row v
        crossing = std::hypot(u - sensor.camera.u0_px, vv - sensor.camera.v0_px);
        break;
      }
    }
    EXPECT_NEAR(crossing, expected, 0.35);
  }
}

TEST(OmniRender, TheImageIsAMirrorViewWithForwardUp) {
  // A dark wall on the robot's left only (+y): CAMERA.md step 1 puts the left to the right of (u0, v0).
  const OmniPlan plan = parseOmniPlan("ceiling 2.5 200\nfloor 200\nwall -5 1.2 5 1.2 30\nwall -5 -9 5 -9 200\n");
  OmniRenderOptions opt;
  opt.noise_sigma = 0.0;
  opt.texture_amplitude = 0.0;
  const omni::OmniSensor sensor = omni::exampleConeSensor();
  const OmniFrame f = renderOmniFrame(plan, sensor, Pose2(0, 0, 0), opt, 1);
  const auto grey = [&](double du, double dv) {
    const cv::Vec3b c = f.image.at<cv::Vec3b>(static_cast<int>(std::lround(sensor.camera.v0_px + dv)),
                                             static_cast<int>(std::lround(sensor.camera.u0_px + du)));
    return (c[0] + c[1] + c[2]) / 3.0;
  };
  EXPECT_LT(grey(150, 0), 80.0);   // right in the image: the left wall
  EXPECT_GT(grey(-150, 0), 150.0); // left in the image: bright floor far to the right
  // Facing -y, the wall at +y is behind the robot: below (u0, v0) in the image, and ahead is floor.
  const OmniFrame g = renderOmniFrame(plan, sensor, Pose2(0, 0, -1.5707963267948966), opt, 1);
  const cv::Vec3b up = g.image.at<cv::Vec3b>(static_cast<int>(std::lround(sensor.camera.v0_px - 150)),
                                            static_cast<int>(std::lround(sensor.camera.u0_px)));
  EXPECT_GT((up[0] + up[1] + up[2]) / 3.0, 150.0);
  const cv::Vec3b down = g.image.at<cv::Vec3b>(static_cast<int>(std::lround(sensor.camera.v0_px + 150)),
                                              static_cast<int>(std::lround(sensor.camera.u0_px)));
  EXPECT_LT((down[0] + down[1] + down[2]) / 3.0, 80.0);
}

TEST(OmniDrive, OdometryComposesNoisyIncrementsFromTheOrigin) {
  const OmniPlan plan = twoRoomOmniPlan();
  OmniDriveOptions o;
  o.odometry_noise_m = 0.0;
  o.odometry_noise_rad = 0.0;
  o.odometry_yaw_drift_rad_per_m = 0.0;
  o.odometry_scale_error = 0.0;
  const OmniDrive exact = planOmniDrive(plan, o);
  ASSERT_EQ(exact.truth.size(), 80u);
  EXPECT_DOUBLE_EQ(exact.odometry[0].x, 0.0);
  for (std::size_t k = 0; k < exact.truth.size(); ++k) {
    // Without noise, odometry is the truth seen from the first pose.
    const Pose2 rel = exact.truth[0].inverse() * exact.truth[k];
    EXPECT_NEAR(exact.odometry[k].x, rel.x, 1e-9);
    EXPECT_NEAR(exact.odometry[k].y, rel.y, 1e-9);
    EXPECT_NEAR(wrapAngle(exact.odometry[k].theta - rel.theta), 0.0, 1e-9);
  }
  o.odometry_scale_error = 0.05;
  const OmniDrive scaled = planOmniDrive(plan, o);
  const Pose2 a = scaled.odometry[0].inverse() * scaled.odometry[1], b = exact.odometry[0].inverse() * exact.odometry[1];
  EXPECT_NEAR(a.translation().norm(), 1.05 * b.translation().norm(), 1e-9);
  EXPECT_THROW(planOmniDrive(parseOmniPlan("wall 0 0 1 0 100\nwaypoint 0 0\n"), {}), InvalidArgument);
}

}  // namespace
}  // namespace selfloc::sim
