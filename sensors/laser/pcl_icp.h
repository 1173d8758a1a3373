#pragma once
// PCL's ICP as a peer for the benchmarks (the README's table measures it in the same run as selfloc).
// Its own target and translation unit: PCL's headers are slow to compile.
#include <vector>

#include "engine/pose2.h"

namespace selfloc::laser {

struct PclIcpOptions {
  double max_correspondence_distance = 1.0;  // metres
  int max_iterations = 50;
  double transformation_epsilon = 1e-8;
  double euclidean_fitness_epsilon = 1e-6;
};

struct PclIcpResult {
  Pose2 T_1_2;
  bool converged = false;
  double fitness = 0.0;  // PCL's fitness score (mean squared correspondence distance)
};

// Aligns the points of scan 2 onto those of scan 1 (both in their robot frames) with
// pcl::IterativeClosestPoint constrained to SE(2) (TransformationEstimation2D), from `initial`.
PclIcpResult pclIcpAlign(const std::vector<Vec2>& points1, const std::vector<Vec2>& points2,
                         const Pose2& initial, const PclIcpOptions& options = {});

}  // namespace selfloc::laser
