#pragma once
// CAMERA.md's acceptance of a floor calibration: random floor points within range_m of the robot
// origin, ahead of it (x > 0) and in view of the TRUE calibration, are mapped to their true pixel and
// back to the floor through the ESTIMATED calibration; the distance to the true point is the error.
// Only the composite M T^-1 is scored, so any consistent choice of frame S passes.
#include <cstddef>

#include "engine/vision/floor_projection.h"

namespace selfloc::vision {

struct FloorErrorOptions {
  double range_m = 2.0;     // points within this distance of the robot origin
  std::size_t samples = 4000;  // points drawn (those out of view are redrawn, up to 100 x samples draws)
  unsigned seed = 1;
  void validate() const;
};

struct FloorError {
  double max_m = 0.0;
  double mean_m = 0.0;
  std::size_t points = 0;  // in view and scored; a point the estimate cannot map counts as infinite error
};

// Throws InvalidArgument when the image sizes differ or no sampled point is in view.
FloorError floorCalibrationError(const FloorCalibration& truth, const FloorCalibration& estimate,
                                 const FloorErrorOptions& options = {});

}  // namespace selfloc::vision
