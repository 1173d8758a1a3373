#pragma once
// The centralized reference of cooperative localization (paper section 5, eq. 21): one agent holds the
// joint state x = [x_1; ..; x_n] of all n poses and its 3n x 3n covariance Lambda. O(n^2) storage and
// O(n^2) time per measurement: the baseline the distributed form (distributed_filter.h) must equal.
#include <Eigen/Core>
#include <vector>

#include "engine/cooperative/measurements.h"

namespace selfloc::coop {

class CentralizedFilter {
 public:
  // n robots with independent initial estimates (Lambda block diagonal). Throws InvalidArgument for
  // fewer than one robot, sizes that differ, a non-finite pose or a covariance that is not symmetric PSD.
  CentralizedFilter(const std::vector<PoseVec>& poses, const std::vector<Mat3>& covariances);

  int robots() const { return n_; }
  PoseVec pose(int k) const;
  Mat3 block(int k, int l) const;  // Sigma_kl
  const Eigen::VectorXd& state() const { return x_; }
  const Eigen::MatrixXd& covariance() const { return lambda_; }
  std::size_t bytes() const;  // storage of the state and the covariance

  // Robot k moves by its odometry: x_k <- x_k * u, Lambda <- F Lambda F^T + Q with F the identity
  // except block k (so row and column k change, O(n)). Throws (filter unchanged) for an unknown
  // robot or bad odometry.
  void predict(int robot, const Odometry& u);

  // Eq. 21 with H = [0 .. h_i .. h_j .. 0] linearized at the current estimates. Throws
  // InvalidArgument (filter unchanged) for a measurement that fails Measurement::validate, a model
  // undefined at the estimate, or an innovation covariance that is not positive definite.
  void update(const Measurement& m);

 private:
  void check(int robot) const;
  int n_;
  Eigen::VectorXd x_;
  Eigen::MatrixXd lambda_;
};

}  // namespace selfloc::coop
