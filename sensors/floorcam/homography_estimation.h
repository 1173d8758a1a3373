#pragma once
// The plane-to-image map of a planar target (paper 2.1: "least squares to match the reference square,
// then Newton"): a linear least-squares estimate (normalized DLT) refined by Levenberg-Marquardt on the
// reprojection error. Eigen only; the OpenCV cross-checks live in the tests.
#include <Eigen/Core>
#include <vector>

#include "engine/pose2.h"

namespace selfloc::floorcam {

struct HomographyFitOptions {
  int max_iterations = 100;         // Levenberg-Marquardt iterations
  double relative_tolerance = 1e-12;  // stop when the squared error improves by less than this share
  void validate() const;
};

struct HomographyFit {
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();  // image ~ H (plane, 1); H(2, 2) = 1 when it is not 0
  double rms_px = 0.0;                              // reprojection error over the points
  double max_px = 0.0;
  int iterations = 0;
};

// The least-squares (normalized DLT) homography mapping plane[i] to image[i]. Throws InvalidArgument
// for fewer than 4 correspondences, sizes that differ, non-finite values, or a degenerate configuration
// (three of four points collinear, all points on a line).
Eigen::Matrix3d homographyLeastSquares(const std::vector<Vec2>& plane, const std::vector<Vec2>& image);

// homographyLeastSquares, then Levenberg-Marquardt on sum |image_i - pi(H plane_i)|^2.
HomographyFit fitHomography(const std::vector<Vec2>& plane, const std::vector<Vec2>& image,
                            const HomographyFitOptions& options = {});

// Reprojection error |image - pi(H plane)| per point; infinity for a point mapped to w' = 0.
std::vector<double> reprojectionErrors(const Eigen::Matrix3d& H, const std::vector<Vec2>& plane,
                                       const std::vector<Vec2>& image);

}  // namespace selfloc::floorcam
