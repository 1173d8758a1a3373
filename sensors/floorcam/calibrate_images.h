#pragma once
// The whole calibration from images (what `selfloc floorcam calibrate` runs): match the images to
// POSES.txt by name, check their sizes, find the square in each, calibrate (calibration.h).
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "sensors/floorcam/calibration.h"
#include "sensors/floorcam/calibration_io.h"
#include "sensors/floorcam/square_detection.h"

namespace selfloc::floorcam {

struct CalibrationImage {
  std::string path;  // matched to POSES.txt by its basename; named in messages
  cv::Mat image;     // 8-bit BGR
};

struct ImageCalibration {
  CalibrationResult result;
  std::vector<CalibrationView> views;  // in POSES.txt's order; views[0] defines frame S
  double detect_ms = 0.0;              // square detection, all images
  double estimate_ms = 0.0;            // calibrateFloorCamera
};

// Throws InvalidArgument naming the problem: fewer than options.min_images images, an image with no
// line in `poses` (poses_name is the file, for the message), an image given twice, images of different
// sizes, an empty image, no square in an image (with the detector's reason), poses that cannot
// determine T. Lines of `poses` naming no given image are not used.
ImageCalibration calibrateFromImages(const std::vector<CalibrationImage>& images, const std::vector<PoseLine>& poses,
                                     const std::string& poses_name, const CalibrationOptions& options = {},
                                     const SquareDetectionOptions& detection = {});

}  // namespace selfloc::floorcam
