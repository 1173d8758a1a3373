#pragma once
// A simulated drive for the omnidirectional camera: true poses along an OmniPlan's waypoints and the
// dead-reckoned odometry the robot would report, with a scale error, a yaw drift and random noise on
// every increment (the `omni localize` drive of CAMERA.md section 2).
#include <cstdint>
#include <vector>

#include "engine/geometry/pose2.h"
#include "sensors/sim/omni_plan.h"

namespace selfloc::sim {

struct OmniDriveOptions {
  int frames = 80;
  double frame_period_s = 0.5;
  double heading_baseline_m = 0.5;      // the heading follows the path's chord over this length
  double odometry_scale_error = 0.02;   // every travelled length is reported this much too long
  double odometry_yaw_drift_rad_per_m = 0.01;
  double odometry_noise_m = 0.003;      // per increment, Gaussian, each of x and y
  double odometry_noise_rad = 0.002;    // per increment, Gaussian
  std::uint64_t seed = 1;
  int carried_at = 0;                   // > 0: before this frame the robot is carried (kidnapped) ...
  int carried_frames = 15;              // ... this many frames' spacing ahead along the route; the
                                        // odometry sees no motion there
  void validate() const;                // throws InvalidArgument naming the field
};

struct OmniDrive {
  std::vector<double> t_s;
  std::vector<Pose2> truth;             // map frame
  std::vector<Pose2> odometry;          // odometry frame: the first is (0, 0, 0)
};

// Frames equally spaced along the waypoint polyline (at least two waypoints, else InvalidArgument).
OmniDrive planOmniDrive(const OmniPlan& plan, const OmniDriveOptions& options = {});

}  // namespace selfloc::sim
