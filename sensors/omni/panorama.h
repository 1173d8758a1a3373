#pragma once
// The unwrapped panorama of an omnidirectional image: rows are azimuths, columns image radii, so every
// vertical edge of the scene (a radial line in the image, CAMERA.md step 2) becomes a straight run along
// one row. The maps are built once per sensor; a frame then costs one cv::remap.
#include <vector>

#include <opencv2/core.hpp>

#include "sensors/omni/mirror_model.h"

namespace selfloc::omni {

struct PanoramaOptions {
  double azimuth_step_deg = 0.25;  // row spacing; 0.25 deg is about 1 px of arc at the rim of a 230 px mirror
  double radius_step_px = 1.0;     // column spacing
  double inner_radius_px = 10.0;   // the first column (the azimuth is ill-defined near the centre)
  double rim_margin_px = 1.0;      // the last column stays this far inside the rim's image
  int pad_rows = 8;                // rows repeated on both ends so filters need no wrap-around
  void validate() const;           // throws InvalidArgument naming the field
};

struct Panorama {
  int azimuth_count = 0;        // rows pad_rows ... pad_rows + azimuth_count - 1 cover [-pi, pi)
  int pad_rows = 0;
  double azimuth_step_rad = 0.0;
  int radius_count = 0;
  double inner_radius_px = 0.0, radius_step_px = 0.0;
  cv::Mat map1, map2;           // cv::convertMaps' fixed-point form (CV_16SC2 + CV_16UC1)
  std::vector<int> last_column; // per row: the outermost column whose sample lies inside the image (the
                                // mirror's image may be cut by the frame); -1 when none

  int rows() const { return azimuth_count + 2 * pad_rows; }
  // The azimuth of a (fractional) row, wrapped to (-pi, pi], and the image radius of a column.
  double azimuthOfRow(double row) const;
  double radiusOfColumn(double col) const { return inner_radius_px + col * radius_step_px; }
  double columnOfRadius(double rho_px) const { return (rho_px - inner_radius_px) / radius_step_px; }
};

Panorama makePanorama(const OmniSensor& sensor, const PanoramaOptions& options = {});

// `grey` is 8-bit, one channel, of the sensor's size; `out` becomes rows() x radius_count, 8-bit.
// Samples outside the image read 0.
void unwrapPanorama(const Panorama& pano, const cv::Mat& grey, cv::Mat& out);

}  // namespace selfloc::omni
