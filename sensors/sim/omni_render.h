#pragma once
// A ray tracer for the omnidirectional sensor (paper section 3, CAMERA.md section 2): every sample of
// the image is traced through the mirror model's exact optics (sensors/omni/mirror_model.h) into an
// OmniPlan (textured walls, blocks, floor, ceiling), with the robot's own top plate under the mirror and
// the dark housing outside it. Anti-aliased by supersampling the pixels whose corners see different
// surfaces; Gaussian noise on top. It also returns the truth: every visible vertical edge with its
// azimuth, distance, contrast and the span of image radii where it is imaged.
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "engine/pose2.h"
#include "sensors/omni/mirror_model.h"
#include "sensors/sim/omni_plan.h"

namespace selfloc::sim {

struct OmniRenderOptions {
  int supersample = 4;              // n x n samples in a pixel whose corners see different surfaces
  double noise_sigma = 2.0;         // grey levels, per channel, Gaussian
  double texture_amplitude = 6.0;   // grey levels of the smooth texture of walls and floor
  double robot_radius_m = 0.17;     // the robot's top plate: a disc about the axis ...
  double plate_height_m = 0.45;     // ... at this height above the floor (below the pinhole)
  double plate_grey = 55.0;
  double housing_grey = 22.0;       // what pixels outside the mirror see
  double light_azimuth_deg = 35.0;  // a horizontal light: faces turned to it are brighter
  double shading = 0.25;            // share of a face's grey that depends on the light
  void validate() const;            // throws InvalidArgument naming the field
};

// The truth of one vertical edge in one frame.
struct OmniEdgeTruth {
  int landmark = -1;                // index into OmniPlan::verticalEdges()
  Vec2 world_xy = Vec2::Zero();
  double azimuth_rad = 0.0;         // in the robot frame, (-pi, pi]
  double distance_m = 0.0;          // from the mirror axis
  double contrast = 0.0;            // median grey difference between the two sides of its radial line
  double rho_min_px = 0.0, rho_max_px = 0.0;  // image radii where it is imaged (unoccluded)
  double imaged_length_px = 0.0;    // how much of [rho_min, rho_max] images it (gaps excluded)
  bool contact_imaged = false;      // the floor contact is seen (then at contact_rho_px)
  double contact_rho_px = 0.0;
};

struct OmniFrame {
  cv::Mat image;                    // 8-bit BGR, the sensor's size, with noise
  std::vector<OmniEdgeTruth> edges; // visible edges (imaged over some radius), by landmark index
};

// The robot stands at `pose` (map frame); the sensor axis passes through its origin. `seed` drives
// the noise only (the texture is a function of position).
OmniFrame renderOmniFrame(const OmniPlan& plan, const omni::OmniSensor& sensor, const Pose2& pose,
                          const OmniRenderOptions& options = {}, std::uint64_t seed = 1);

// CAMERA.md's eligibility of a true edge: contrast >= 8 grey levels, imaged over >= 8 px of radius and
// >= 1.5 deg from every other visible edge.
std::vector<bool> eligibleEdges(const std::vector<OmniEdgeTruth>& edges);

}  // namespace selfloc::sim
