#pragma once
// PCL's ICP as a peer for the benchmarks (the README's table measures it in the same run as selfloc).
// Its own target and translation unit: PCL's headers are slow to compile.
#include <vector>

#include "engine/geometry/pose2.h"

namespace selfloc::laser {

// One pcl::IterativeClosestPoint::align call: its correspondence gate and iteration cap.
struct PclIcpStage {
  double max_correspondence_distance = 1.0;  // metres
  int max_iterations = 50;
};

// The defaults are the configuration `selfloc pairs --method pcl-icp --prior noisy` uses (a guess within
// about 0.3 m / 10 deg; docs/tuning-notes.md has the measurements behind it).
struct PclIcpOptions {
  // Coarse-to-fine: each stage is one align call started from the previous one's result (the first
  // from `initial`). Empty: no alignment, the initial guess is returned.
  std::vector<PclIcpStage> stages{{0.5, 30}, {0.25, 30}, {0.1, 30}};
  // PCL's stopping rules, shared by the stages (a stage stops at its cap, or when the last iteration
  // moved less than both transformation epsilons, or changed the correspondences' MSE by less than
  // the relative euclidean_fitness_epsilon):
  double transformation_epsilon = 1e-6;  // squared translation change, m^2 (1 mm)
  double rotation_epsilon = 1e-6;        // 1 - cos(rotation change) (0.08 deg)
  double euclidean_fitness_epsilon = 1e-5;
  bool reciprocal_correspondences = false;  // setUseReciprocalCorrespondences
  double max_range = 0.0;  // metres: drop points farther than this from the robot origin (0: keep all)
};

struct PclIcpResult {
  Pose2 T_1_2;
  bool converged = false;
  double fitness = 0.0;  // PCL's fitness score (mean squared correspondence distance)
  int iterations = 0;    // summed over the stages
};

// Aligns the points of scan 2 onto those of scan 1 (both in their robot frames) with
// pcl::IterativeClosestPoint constrained to SE(2) (TransformationEstimation2D), from `initial`.
// Fewer than 3 points in either scan (after max_range): returns `initial`, not converged.
PclIcpResult pclIcpAlign(const std::vector<Vec2>& points1, const std::vector<Vec2>& points2,
                         const Pose2& initial, const PclIcpOptions& options = {});

}  // namespace selfloc::laser
