#include "engine/cooperative/centralized_filter.h"

#include <Eigen/Cholesky>

#include "engine/error.h"

namespace selfloc::coop {

CentralizedFilter::CentralizedFilter(const std::vector<PoseVec>& poses, const std::vector<Mat3>& covariances)
    : n_(static_cast<int>(poses.size())) {
  if (poses.empty()) throw InvalidArgument("centralized filter: at least one robot");
  if (covariances.size() != poses.size())
    throw InvalidArgument("centralized filter: " + std::to_string(poses.size()) + " poses but " +
                          std::to_string(covariances.size()) + " covariances");
  x_.resize(3 * n_);
  lambda_ = Eigen::MatrixXd::Zero(3 * n_, 3 * n_);
  for (int k = 0; k < n_; ++k) {
    requireFinite(poses[k], "centralized filter: initial pose of robot " + std::to_string(k));
    requireCovariance(covariances[k], false, "centralized filter: initial covariance of robot " + std::to_string(k));
    x_.segment<3>(3 * k) = poses[k];
    x_(3 * k + 2) = wrapAngle(x_(3 * k + 2));
    lambda_.block<3, 3>(3 * k, 3 * k) = covariances[k];
  }
}

void CentralizedFilter::check(int robot) const {
  if (robot < 0 || robot >= n_)
    throw InvalidArgument("centralized filter: unknown robot " + std::to_string(robot) + " (robots are 0.." +
                          std::to_string(n_ - 1) + ")");
}

PoseVec CentralizedFilter::pose(int k) const {
  check(k);
  return x_.segment<3>(3 * k);
}

Mat3 CentralizedFilter::block(int k, int l) const {
  check(k);
  check(l);
  return lambda_.block<3, 3>(3 * k, 3 * l);
}

std::size_t CentralizedFilter::bytes() const {
  return sizeof(*this) + sizeof(double) * static_cast<std::size_t>(x_.size() + lambda_.size());
}

void CentralizedFilter::predict(int robot, const Odometry& u) {
  check(robot);
  u.validate();
  const MotionStep step = moveByOdometry(x_.segment<3>(3 * robot), u);
  const int o = 3 * robot;
  x_.segment<3>(o) = step.pose;
  // F Lambda F^T with F = I except block k: row block k <- F_k row k, column block k <- column k F_k^T
  // (the diagonal block gets both).
  const Eigen::MatrixXd row = step.F * lambda_.middleRows(o, 3);
  lambda_.middleRows(o, 3) = row;
  const Eigen::MatrixXd col = lambda_.middleCols(o, 3) * step.F.transpose();
  lambda_.middleCols(o, 3) = col;
  lambda_.block<3, 3>(o, o) += step.process_noise;
}

void CentralizedFilter::update(const Measurement& m) {
  m.validate(n_);
  const int i = m.robot_i, j = m.robot_j;
  const PoseVec xj = j == kNoRobot ? PoseVec::Zero() : PoseVec(x_.segment<3>(3 * j));
  const Linearization L = linearize(m, x_.segment<3>(3 * i), xj);
  // U = H Lambda (m x 3n): only the row blocks of i and j take part.
  Eigen::MatrixXd U = L.h_i * lambda_.middleRows(3 * i, 3);
  if (j != kNoRobot) U.noalias() += L.h_j * lambda_.middleRows(3 * j, 3);
  Eigen::MatrixXd S = U.middleCols(3 * i, 3) * L.h_i.transpose() + m.noise;
  if (j != kNoRobot) S.noalias() += U.middleCols(3 * j, 3) * L.h_j.transpose();
  S = 0.5 * (S + S.transpose());
  const Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success || !S.allFinite())
    throw InvalidArgument(m.describe() + ": the innovation covariance is not positive definite");
  // K = Lambda H^T S^-1 = U^T S^-1 (eq. 21); x += K nu; Lambda -= K U.
  const Eigen::MatrixXd K = llt.solve(U).transpose();
  x_.noalias() += K * L.innovation;
  for (int k = 0; k < n_; ++k) x_(3 * k + 2) = wrapAngle(x_(3 * k + 2));
  lambda_.noalias() -= K * U;
}

}  // namespace selfloc::coop
