#include "engine/mapping/pose_graph.h"

#include "engine/mapping/pose_graph_covariance.h"

namespace selfloc {

// Two sigmas are a diagonal covariance: one solver (pose_graph_covariance.cpp) serves both edge kinds.
PoseGraphResult optimizePoseGraph(const std::vector<Pose2>& poses, const std::vector<PoseEdge>& edges,
                                  const PoseGraphOptions& options) {
  std::vector<CovarianceEdge> full;
  full.reserve(edges.size());
  for (const PoseEdge& e : edges) {
    const double vt = e.sigma_translation * e.sigma_translation, vr = e.sigma_rotation * e.sigma_rotation;
    full.push_back({e.from, e.to, e.T_from_to, Eigen::Vector3d(vt, vt, vr).asDiagonal(), e.loop});
  }
  return optimizePoseGraph(poses, full, options);
}

}  // namespace selfloc
