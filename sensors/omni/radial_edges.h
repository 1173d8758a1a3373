#pragma once
// Vertical edges of the environment seen by the omnidirectional sensor (paper section 3.2): each images
// as a radial line (CAMERA.md step 2), so in the panorama (sensors/omni/panorama.h) it is a run along
// one azimuth row of the azimuthal gradient. The azimuth is refined below the row spacing by fitting the
// line: a sub-row peak of the gradient profile at every radius of the run, averaged; the floor contact is
// the run's end nearest the centre on a floor-imaging part of the mirror, refined on the image to a
// fraction of a pixel by locating the floor/wall boundary on both sides of the line, and mapped to a
// distance through the mirror model.
#include <optional>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "sensors/omni/mirror_model.h"
#include "sensors/omni/panorama.h"

namespace selfloc::omni {

struct RadialEdgeOptions {
  PanoramaOptions panorama;
  double min_run_px = 8.0;             // shortest radial run of gradient that makes an edge
  double max_gap_px = 2.0;             // weak samples bridged inside a run
  double hysteresis = 0.5;             // a run extends over samples above this share of the threshold
  double max_drift_rows = 1.5;         // a line drifting more rows than this over its run is not radial
  double noise_factor = 3.0;           // gradient threshold = this x the robust noise of its radius ...
  double min_contrast = 5.0;           // ... and at least this step, grey levels
  double rim_reach_px = 4.0;           // a line must reach this close to the rim's image ...
  double long_run_px = 30.0;           // ... unless it is at least this long
  double suppression_deg = 0.6;        // non-maximum suppression across azimuth
  double contact_search_px = 4.0;      // the floor/wall boundary is looked for this far out of the run's
                                       // end (half as far in)
  int contact_samples = 6;             // boundary samples on each side of the line ...
  double contact_first_arc_px = 2.0;   // ... from this arc (px) away from it, 1 px apart
  double contact_agree_px = 1.0;       // the two sides' contacts are averaged when this close
  double blind_margin_px = 0.5;        // an end this close to a part boundary (the junction) is no contact
  void validate() const;               // throws InvalidArgument naming the field
};

struct RadialEdge {
  double azimuth_rad = 0.0;            // robot frame, (-pi, pi]
  std::optional<double> distance_m;    // the floor contact's distance from the axis; nullopt: not imaged
  double strength = 0.0;               // mean contrast (grey levels) x sqrt(run length / 10 px)
  double contact_rho_px = 0.0;         // image radius of the run's inner end (refined)
  double outer_rho_px = 0.0;           // image radius of its outer end
  int sign = 0;                        // +1: brighter counter-clockwise of the line
};

// Built once per sensor: the panorama maps and the floor bands.
class RadialEdgeDetector {
 public:
  explicit RadialEdgeDetector(const OmniSensor& sensor, const RadialEdgeOptions& options = {});

  // `image`: 8-bit BGR or grey of the sensor's size (else InvalidArgument). Edges by azimuth.
  std::vector<RadialEdge> detect(const cv::Mat& image) const;

  const OmniSensor& sensor() const { return sensor_; }
  const Panorama& panorama() const { return pano_; }

 private:
  // The floor contact from boundary samples (azimuth offset from the line, image radius) on one side:
  // the floor points of the wall's base fitted by a line on the floor and met with the edge's ray.
  // nullopt when the samples are not all on one floor band or do not lie on a line (1 px).
  struct LineContact {
    double rho_px = 0.0;
    std::optional<double> distance_m;  // nullopt: the line meets the ray off the band
  };
  std::optional<LineContact> floorLineContact(const std::vector<std::pair<double, double>>& pts) const;

  OmniSensor sensor_;
  RadialEdgeOptions options_;
  Panorama pano_;
  std::vector<FloorBand> bands_;
  std::optional<double> junction_px_;
};

}  // namespace selfloc::omni
