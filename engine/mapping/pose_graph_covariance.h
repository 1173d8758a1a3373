#pragma once
// SE(2) pose-graph optimization with a full covariance per edge (Ceres). A scan matched in a corridor
// knows its position across the corridor to a centimetre and along it hardly at all; an edge with
// one sigma for both directions either holds the along-corridor guess as firmly as the rest (and a
// loop closure then bends the corridor instead of stretching it) or gives up the centimetre across.
#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "engine/mapping/pose_graph.h"

namespace selfloc {

struct CovarianceEdge {
  std::size_t from = 0, to = 0;
  Pose2 T_from_to;  // measured pose of `to` in the frame of `from`
  // Covariance of the measurement's (x, y, theta), metres and radians; symmetric positive definite.
  Eigen::Matrix3d covariance = Eigen::Vector3d(0.05 * 0.05, 0.05 * 0.05, 0.01 * 0.01).asDiagonal();
  bool loop = false;  // robust loss (PoseGraphOptions::loop_loss_scale) when true
};

// The covariance of T_from_to's (x, y, theta) for a registration whose Gauss-Newton Hessian `H` is
// over a left perturbation of T_from_to in the frame of `from` (PointMatchResult::hessian): the
// inverse of H / point_sigma^2, with each direction's standard deviation capped at max_sigma_* (what
// the Hessian leaves open is then only as uncertain as the caller's bound) and at least min_sigma_*.
Eigen::Matrix3d registrationCovariance(const Eigen::Matrix3d& H, const Pose2& T_from_to, double point_sigma,
                                       double min_sigma_translation, double min_sigma_rotation,
                                       double max_sigma_translation, double max_sigma_rotation);

// Optimizes `poses` (pose 0 held fixed) against `edges`. Throws InvalidArgument for an edge naming a
// pose that does not exist or a covariance that is not positive definite.
PoseGraphResult optimizePoseGraph(const std::vector<Pose2>& poses, const std::vector<CovarianceEdge>& edges,
                                  const PoseGraphOptions& options = {});

}  // namespace selfloc
