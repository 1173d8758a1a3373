#pragma once
// SE(2) pose-graph optimization (Ceres Solver): the sequential matches and the loop closures of a
// batch integration as relative-pose constraints; loop edges under a robust loss so that a wrong loop
// that slipped through the consistency checks bends the trajectory less than a right one corrects it.
#include <cstddef>
#include <vector>

#include "engine/error.h"
#include "engine/geometry/pose2.h"

namespace selfloc {

struct PoseEdge {
  std::size_t from = 0, to = 0;
  Pose2 T_from_to;               // measured pose of `to` in the frame of `from`
  double sigma_translation = 0.05;  // metres
  double sigma_rotation = 0.01;     // radians
  bool loop = false;             // robust loss when true
};

struct PoseGraphOptions {
  double loop_loss_scale = 1.0;  // Cauchy loss scale on the whitened loop residuals
  int max_iterations = 100;
  int threads = 0;  // 0: all cores
};

struct PoseGraphResult {
  std::vector<Pose2> poses;
  double initial_cost = 0.0, final_cost = 0.0;
  int iterations = 0;
  bool converged = false;
};

// Optimizes `poses` (pose 0 held fixed) against `edges`.
PoseGraphResult optimizePoseGraph(const std::vector<Pose2>& poses, const std::vector<PoseEdge>& edges,
                                  const PoseGraphOptions& options = {});

}  // namespace selfloc
