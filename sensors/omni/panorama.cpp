#include "sensors/omni/panorama.h"

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "engine/error.h"
#include "engine/geometry/pose2.h"

namespace selfloc::omni {

void PanoramaOptions::validate() const {
  if (!(azimuth_step_deg > 0.0 && azimuth_step_deg <= 5.0))
    throw InvalidArgument("panorama azimuth_step_deg must lie in (0, 5]");
  if (!(radius_step_px > 0.0 && radius_step_px <= 10.0))
    throw InvalidArgument("panorama radius_step_px must lie in (0, 10]");
  if (!(inner_radius_px >= 0.0)) throw InvalidArgument("panorama inner_radius_px must be >= 0");
  if (!(rim_margin_px >= 0.0)) throw InvalidArgument("panorama rim_margin_px must be >= 0");
  if (pad_rows < 1 || pad_rows > 1000) throw InvalidArgument("panorama pad_rows must lie in [1, 1000]");
}

double Panorama::azimuthOfRow(double row) const {
  return wrapAngle(-std::numbers::pi + (row - pad_rows) * azimuth_step_rad);
}

Panorama makePanorama(const OmniSensor& sensor, const PanoramaOptions& options) {
  options.validate();
  Panorama p;
  p.azimuth_count = static_cast<int>(std::lround(360.0 / options.azimuth_step_deg));
  p.azimuth_step_rad = 2.0 * std::numbers::pi / p.azimuth_count;
  p.pad_rows = options.pad_rows;
  p.inner_radius_px = options.inner_radius_px;
  p.radius_step_px = options.radius_step_px;
  const double outer = rimImageRadius(sensor) - options.rim_margin_px;
  p.radius_count = std::max(2, static_cast<int>(std::floor((outer - p.inner_radius_px) / p.radius_step_px)) + 1);
  cv::Mat mx(p.rows(), p.radius_count, CV_32F), my(p.rows(), p.radius_count, CV_32F);
  p.last_column.assign(p.rows(), -1);
  const double W = sensor.camera.image_width, H = sensor.camera.image_height;
  for (int j = 0; j < p.rows(); ++j) {
    const double phi = -std::numbers::pi + (j - p.pad_rows) * p.azimuth_step_rad;
    const double s = std::sin(phi), c = std::cos(phi);
    auto* px = mx.ptr<float>(j);
    auto* py = my.ptr<float>(j);
    for (int i = 0; i < p.radius_count; ++i) {
      const double rho = p.radiusOfColumn(i);
      px[i] = static_cast<float>(sensor.camera.u0_px + rho * s);
      py[i] = static_cast<float>(sensor.camera.v0_px - rho * c);
      if (px[i] >= 0.5f && py[i] >= 0.5f && px[i] <= W - 1.5 && py[i] <= H - 1.5 && p.last_column[j] == i - 1)
        p.last_column[j] = i;
    }
  }
  cv::convertMaps(mx, my, p.map1, p.map2, CV_16SC2);
  return p;
}

void unwrapPanorama(const Panorama& pano, const cv::Mat& grey, cv::Mat& out) {
  if (grey.type() != CV_8UC1) throw InvalidArgument("unwrapPanorama: the image must be 8-bit grey");
  cv::remap(grey, out, pano.map1, pano.map2, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
}

}  // namespace selfloc::omni
