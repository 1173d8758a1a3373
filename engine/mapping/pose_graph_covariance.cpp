#include "engine/mapping/pose_graph_covariance.h"

#include <ceres/ceres.h>
#include <tbb/info.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>

#include "engine/error.h"

namespace selfloc {

namespace {

template <class T>
T wrap(const T& a) {
  return ceres::atan2(ceres::sin(a), ceres::cos(a));
}

// The measured pose of `to` in `from`'s frame against the one the estimates imply, whitened by the
// square root of the information (L^T L = covariance^-1).
struct WhitenedRelativePoseError {
  WhitenedRelativePoseError(const Pose2& m, const Eigen::Matrix3d& L) : m_(m), L_(L) {}

  template <class T>
  bool operator()(const T* a, const T* b, T* r) const {
    const T c = ceres::cos(a[2]), s = ceres::sin(a[2]);
    const T dx = b[0] - a[0], dy = b[1] - a[1];
    const T e[3] = {c * dx + s * dy - T(m_.x), -s * dx + c * dy - T(m_.y), wrap(b[2] - a[2] - T(m_.theta))};
    for (int i = 0; i < 3; ++i) r[i] = T(L_(i, 0)) * e[0] + T(L_(i, 1)) * e[1] + T(L_(i, 2)) * e[2];
    return true;
  }

  Pose2 m_;
  Eigen::Matrix3d L_;
};

}  // namespace

Eigen::Matrix3d registrationCovariance(const Eigen::Matrix3d& H, const Pose2& T, double point_sigma,
                                       double min_t, double min_r, double max_t, double max_r) {
  if (!(point_sigma > 0 && min_t > 0 && min_r > 0 && max_t >= min_t && max_r >= min_r))
    throw InvalidArgument("registration covariance sigmas must be > 0 and max >= min");
  // The perturbation delta maps to the measurement's (x, y, theta) by A = [I, perp(t); 0, 1].
  Eigen::Matrix3d A = Eigen::Matrix3d::Identity();
  A(0, 2) = -T.y, A(1, 2) = T.x;
  // Information over the perturbation, in units where translation and rotation are comparable:
  // cap and floor each eigen-direction, then back.
  // delta = S delta_s: max_t of scaled rotation is max_r radians.
  const Eigen::Matrix3d S = Eigen::Vector3d(1.0, 1.0, max_r / max_t).asDiagonal();
  const Eigen::Matrix3d Hs = S * (H / (point_sigma * point_sigma)) * S;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(0.5 * (Hs + Hs.transpose()));
  Eigen::Vector3d var;
  for (int i = 0; i < 3; ++i) {
    const double lambda = std::max(eig.eigenvalues()(i), 0.0);
    var(i) = std::min(max_t * max_t, lambda > 0 ? 1.0 / lambda : max_t * max_t);
  }
  const Eigen::Matrix3d cov_s = eig.eigenvectors() * var.asDiagonal() * eig.eigenvectors().transpose();
  Eigen::Matrix3d cov = S * cov_s * S;
  cov += Eigen::Vector3d(min_t * min_t, min_t * min_t, min_r * min_r).asDiagonal();
  return A * cov * A.transpose();
}

PoseGraphResult optimizePoseGraph(const std::vector<Pose2>& poses, const std::vector<CovarianceEdge>& edges,
                                  const PoseGraphOptions& options) {
  PoseGraphResult out;
  out.poses = poses;
  if (poses.size() < 2 || edges.empty()) return out;
  std::vector<std::array<double, 3>> x(poses.size());
  for (std::size_t k = 0; k < poses.size(); ++k) x[k] = {poses[k].x, poses[k].y, poses[k].theta};
  ceres::Problem problem;
  for (const CovarianceEdge& e : edges) {
    if (e.from >= poses.size() || e.to >= poses.size() || e.from == e.to)
      throw InvalidArgument("pose graph edge names a pose that does not exist");
    if (!e.covariance.allFinite() || Eigen::LLT<Eigen::Matrix3d>(e.covariance).info() != Eigen::Success)
      throw InvalidArgument("pose graph edge covariance is not positive definite");
    const Eigen::LLT<Eigen::Matrix3d> llt(e.covariance.inverse());
    if (llt.info() != Eigen::Success) throw InvalidArgument("pose graph edge covariance is not positive definite");
    const Eigen::Matrix3d L = llt.matrixU();  // L^T L = information
    auto* cost = new ceres::AutoDiffCostFunction<WhitenedRelativePoseError, 3, 3, 3>(
        new WhitenedRelativePoseError(e.T_from_to, L));
    ceres::LossFunction* loss = e.loop ? new ceres::CauchyLoss(options.loop_loss_scale) : nullptr;
    problem.AddResidualBlock(cost, loss, x[e.from].data(), x[e.to].data());
  }
  problem.SetParameterBlockConstant(x[0].data());
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = options.max_iterations;
  // The project's one thread setting: 0 is all cores here too (Ceres itself reads 0 as one thread).
  so.num_threads = options.threads > 0 ? options.threads : tbb::info::default_concurrency();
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
