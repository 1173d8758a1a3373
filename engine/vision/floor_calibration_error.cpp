#include "engine/vision/floor_calibration_error.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "engine/error.h"

namespace selfloc::vision {

void FloorErrorOptions::validate() const {
  if (!(range_m > 0.0) || !std::isfinite(range_m)) throw InvalidArgument("floor error: range_m must be > 0");
  if (samples == 0) throw InvalidArgument("floor error: samples must be > 0");
}

FloorError floorCalibrationError(const FloorCalibration& truth, const FloorCalibration& estimate,
                                 const FloorErrorOptions& options) {
  options.validate();
  truth.validate();
  estimate.validate();
  if (truth.image_width != estimate.image_width || truth.image_height != estimate.image_height)
    throw InvalidArgument("floor error: the calibrations are for different image sizes");
  std::mt19937_64 rng(options.seed);
  // Uniform over the half disc x > 0, r < range.
  std::uniform_real_distribution<double> ur(0.0, 1.0), ua(-0.5 * std::numbers::pi, 0.5 * std::numbers::pi);
  FloorError e;
  double sum = 0.0;
  const double W = truth.image_width, H = truth.image_height;
  for (std::size_t draws = 0; e.points < options.samples && draws < 100 * options.samples; ++draws) {
    const double r = options.range_m * std::sqrt(ur(rng)), a = ua(rng);
    const Vec2 p(r * std::cos(a), r * std::sin(a));
    const auto px = projectToPixel(truth, p);
    if (!px || px->x() < -0.5 || px->y() < -0.5 || px->x() > W - 0.5 || px->y() > H - 0.5) continue;
    const auto back = pixelToFloor(estimate, *px);
    const double d = back ? (*back - p).norm() : std::numeric_limits<double>::infinity();
    e.max_m = std::max(e.max_m, d);
    sum += d;
    ++e.points;
  }
  if (e.points == 0) throw InvalidArgument("floor error: no floor point within range_m is in view");
  e.mean_m = sum / static_cast<double>(e.points);
  return e;
}

}  // namespace selfloc::vision
