#include "engine/pose_graph.h"

#include <ceres/ceres.h>

#include <cmath>

#include "engine/error.h"

namespace selfloc {

namespace {

template <class T>
T wrap(const T& a) {
  // (-pi, pi] for Jets too: atan2 of the angle's sine and cosine.
  return ceres::atan2(ceres::sin(a), ceres::cos(a));
}

// Residual of one relative-pose measurement: the measured pose of `to` in `from`'s frame against
// the one the current estimates imply, whitened by the edge's sigmas.
struct RelativePoseError {
  RelativePoseError(const Pose2& m, double st, double sr) : m_(m), st_(st), sr_(sr) {}

  template <class T>
  bool operator()(const T* a, const T* b, T* r) const {
    const T c = ceres::cos(a[2]), s = ceres::sin(a[2]);
    const T dx = b[0] - a[0], dy = b[1] - a[1];
    const T x = c * dx + s * dy, y = -s * dx + c * dy;  // b in a's frame
    r[0] = (x - T(m_.x)) / T(st_);
    r[1] = (y - T(m_.y)) / T(st_);
    r[2] = wrap(b[2] - a[2] - T(m_.theta)) / T(sr_);
    return true;
  }

  Pose2 m_;
  double st_, sr_;
};

}  // namespace

PoseGraphResult optimizePoseGraph(const std::vector<Pose2>& poses, const std::vector<PoseEdge>& edges,
                                  const PoseGraphOptions& options) {
  PoseGraphResult out;
  out.poses = poses;
  if (poses.size() < 2 || edges.empty()) return out;
  std::vector<std::array<double, 3>> x(poses.size());
  for (std::size_t k = 0; k < poses.size(); ++k) x[k] = {poses[k].x, poses[k].y, poses[k].theta};
  ceres::Problem problem;
  for (const PoseEdge& e : edges) {
    if (e.from >= poses.size() || e.to >= poses.size() || e.from == e.to)
      throw InvalidArgument("pose graph edge names a pose that does not exist");
    auto* cost = new ceres::AutoDiffCostFunction<RelativePoseError, 3, 3, 3>(
        new RelativePoseError(e.T_from_to, e.sigma_translation, e.sigma_rotation));
    ceres::LossFunction* loss = e.loop ? new ceres::CauchyLoss(options.loop_loss_scale) : nullptr;
    problem.AddResidualBlock(cost, loss, x[e.from].data(), x[e.to].data());
  }
  problem.SetParameterBlockConstant(x[0].data());
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = options.max_iterations;
  so.num_threads = std::max(1, options.threads);
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  for (std::size_t k = 0; k < poses.size(); ++k) out.poses[k] = Pose2(x[k][0], x[k][1], x[k][2]);
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.iterations = static_cast<int>(summary.iterations.size());
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  return out;
}

}  // namespace selfloc
