#pragma once
// Finds the white calibration square (CAMERA.md: the only bright square in view, wholly inside the
// image, on a darker and possibly textured floor) and locates its four vertices to a fraction of a
// pixel: candidate quadrilaterals from thresholded contours (OpenCV), then each side's edge found along
// normal profiles at the mid level between the square and the floor, a robust line fitted to each side
// (the sides of a floor square stay straight under a pinhole camera) and the vertices taken as the
// intersections of adjacent lines.
#include <array>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "engine/pose2.h"

namespace selfloc::floorcam {

struct SquareDetectionOptions {
  double min_area_px = 150.0;        // the square's smallest image area
  double max_area_fraction = 0.5;    // and its largest share of the image
  double min_fill = 0.85;            // contour area / quadrilateral area of a candidate
  double min_contrast = 20.0;        // grey levels between the square's inside and its surroundings
  int border_margin_px = 2;          // vertices closer to the border: not wholly inside, rejected
  double max_edge_rms_px = 0.6;      // edge points' spread about a side's fitted line
  void validate() const;
};

struct DetectedSquare {
  // Vertices in pixels (CAMERA.md convention), in counter-clockwise order on the displayed image (the
  // first one arbitrary).
  std::array<Vec2, 4> vertices_px;
  double contrast = 0.0;     // mean grey inside minus around, levels
  double edge_rms_px = 0.0;  // worst side's spread of edge points about its line
};

// The square in a BGR (or grey) 8-bit image; nullopt when there is none that passes the checks.
// `why` (optional) receives the reason when there is none, for the error message.
std::optional<DetectedSquare> detectSquare(const cv::Mat& image, const SquareDetectionOptions& options = {},
                                          std::string* why = nullptr);

}  // namespace selfloc::floorcam
