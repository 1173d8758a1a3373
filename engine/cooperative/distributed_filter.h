#pragma once
// The distributed form of cooperative localization (paper section 5, eqs. 22-25): no agent holds the
// joint covariance. Robot k keeps its own pose x_k, its covariance Sigma_kk and its cross-correlations
// with every other robot: O(n) storage; a measurement costs each robot O(n) time.
//
// The scheme (also in docs/cooperative.md):
//
// * Factored cross-correlations. Robot k stores Phi_k (3x3) and sigma_kl for l != k such that
//   Sigma_kl = Phi_k sigma_kl Phi_l^T. When robot k moves by odometry (F_k = d x_k' / d x_k) the joint
//   covariance changes by Sigma_kl' = F_k Sigma_kl for every l (and Sigma_lk' = Sigma_lk F_k^T); robot k
//   gets exactly that by Phi_k <- F_k Phi_k alone, so a prediction is O(1), local, with no message, and
//   the other robots' sigma_lk need not change. (For the odometry model F_k is the identity plus the
//   net displacement in its third column, so Phi_k stays the identity plus the displacement since the
//   start: it never grows ill-conditioned.)
//
// * One measurement z = h(x_i, x_j) + w taken by robot i of robot j (or of a landmark: no j). Let
//   u_l = h_i Sigma_il + h_j Sigma_jl (m x 3), the l-th block of H Lambda, and v_l = u_l Phi_l^-T.
//   1. Robot i linearizes at x_i and robot j's published (x_j, Sigma_jj, Phi_j) and broadcasts the O(1)
//      BroadcastTerms: h_i, h_j, x_i, x_j, the innovation, S = H Lambda H^T + R (eq. 22: for a vector
//      reading h_i Sigma_ij h_j^T + its transpose replaces the scalar 2 h_i Sigma_ij h_j^T), Phi_i, Phi_j.
//   2. Every robot l answers with its ColumnTerm v_l, O(1) from what it stores: with a_i = h_i Phi_i,
//      v_l = a_i sigma_li^T + a_j sigma_lj^T (robots i and j use their own Sigma_ii, Sigma_jj).
//   3. Every robot k, with all n ColumnTerms: x_k += u_k^T S^-1 nu (eq. 23), Sigma_kk -= u_k^T S^-1 u_k
//      (eq. 24), and sigma_kl -= v_k^T S^-1 v_l for every l (eq. 25 in factored form): O(n).
//   The paper broadcasts only the O(1) terms and says eq. 25's right factor (h_i Sigma_il + h_j Sigma_jl)
//   comes from what robot k stores; it does not: Sigma_il is robot i's (and l's) datum, not k's. Step 2
//   supplies it: each robot contributes its own O(1) block, so every robot still sends O(1) and
//   receives O(n) per measurement, and the result equals eq. 21 to rounding.
#include <Eigen/Core>
#include <memory>
#include <span>
#include <tbb/task_arena.h>
#include <vector>

#include "engine/cooperative/cooperative_options.h"
#include "engine/cooperative/measurements.h"


namespace selfloc::coop {

// What a robot tells the others about itself: its pose, covariance and factor Phi.
struct RobotState {
  int robot = 0;
  PoseVec pose = PoseVec::Zero();
  Mat3 covariance = Mat3::Zero();
  Mat3 phi = Mat3::Identity();
};

// The O(1) terms the measuring robot i broadcasts for one measurement (eqs. 22-23).
struct BroadcastTerms {
  int robot_i = 0;
  int robot_j = kNoRobot;  // kNoRobot: a landmark measurement
  int rows = 0;            // m, the size of the reading
  MeasJac h_i, h_j;        // m x 3 Jacobians (h_j zero without a second robot)
  PoseVec x_i = PoseVec::Zero(), x_j = PoseVec::Zero();  // the linearization points
  MeasVec innovation;      // nu = z - h(x_i, x_j), angles wrapped
  MeasMat innovation_cov;  // S = H Lambda H^T + R (eq. 22), symmetric positive definite
  Mat3 phi_i = Mat3::Identity(), phi_j = Mat3::Identity();  // the factors of robots i and j
  // InvalidArgument for an unknown robot, sizes that do not match rows, a non-finite value, an S that
  // is not positive definite or a singular factor.
  void validate(int robots) const;
};

// Robot l's answer to a broadcast: v_l = (h_i Sigma_il + h_j Sigma_jl) Phi_l^-T. Rows >= m are zero.
struct ColumnTerm {
  int robot = 0;
  Mat3 v = Mat3::Zero();
};

// The update of one robot's pose and covariance from its own column (eqs. 23, 24): what robot l does
// to itself, and what any robot does to its copy of l's published state.
RobotState updatedState(const RobotState& s, const BroadcastTerms& b, const ColumnTerm& c);

class DistributedRobot {
 public:
  // Robot `id` of `robots`, with an initial estimate independent of the others' (all sigma_kl zero).
  // Throws InvalidArgument for an id outside [0, robots), a non-finite pose, a covariance that is not
  // symmetric PSD, or bad options.
  DistributedRobot(int id, int robots, const PoseVec& pose, const Mat3& covariance,
                   const DistributedFilterOptions& options = {});
  ~DistributedRobot();
  DistributedRobot(DistributedRobot&&) noexcept;
  DistributedRobot& operator=(DistributedRobot&&) noexcept;

  int id() const { return id_; }
  int robots() const { return static_cast<int>(sigma_.size()); }
  int threads() const;
  RobotState state() const { return {id_, pose_, covariance_, phi_}; }
  const PoseVec& pose() const { return pose_; }
  const Mat3& covariance() const { return covariance_; }
  const Mat3& factor() const { return phi_; }
  // Sigma_kl = Phi_k sigma_kl Phi_l^T, given robot l's factor (l == id: Sigma_kk).
  Mat3 crossCovariance(int l, const Mat3& phi_l) const;
  std::size_t bytes() const;  // what this robot stores: O(n)

  // Moves by odometry: pose, covariance and Phi <- F Phi. O(1), no message. Throws (unchanged) for bad
  // odometry.
  void predict(const Odometry& u);

  // Step 1, on the measuring robot (m.robot_i == id): linearizes at its own pose and `observed`, the
  // published state of robot m.robot_j (ignored, may be null, for a landmark). Throws InvalidArgument for
  // a measurement that fails validate, a measurement of another robot, a missing or mismatched observed
  // state, a model undefined at the estimates.
  BroadcastTerms broadcast(const Measurement& m, const RobotState* observed) const;

  // Step 2: this robot's column. O(1). Throws for terms that fail validate.
  ColumnTerm column(const BroadcastTerms& b) const;

  // Step 3: eqs. 23-25 with every robot's column (columns[l].robot == l). O(n), the cross-correlations
  // in this robot's task_arena. Throws InvalidArgument (robot unchanged) when checkUpdate does.
  void update(const BroadcastTerms& b, std::span<const ColumnTerm> columns);
  void checkUpdate(const BroadcastTerms& b, std::span<const ColumnTerm> columns) const;

 private:
  int id_;
  DistributedFilterOptions options_;
  PoseVec pose_;
  Mat3 covariance_;
  Mat3 phi_ = Mat3::Identity();
  std::vector<Mat3> sigma_;  // sigma_kl for l = 0..n-1 (the entry l == id is unused)
  std::unique_ptr<tbb::task_arena> arena_;
};

// All n robots in one process, the messages passed by value: what `coop simulate` and the tests run.
class DistributedFleet {
 public:
  DistributedFleet(const std::vector<PoseVec>& poses, const std::vector<Mat3>& covariances,
                   const DistributedFilterOptions& options = {});
  int robots() const { return static_cast<int>(robots_.size()); }
  const DistributedRobot& robot(int k) const;

  void predict(int robot, const Odometry& u);  // robot k alone, O(1)
  // Steps 1-3 for every robot; throws (every robot unchanged) for bad input.
  void update(const Measurement& m);

  Eigen::VectorXd jointState() const;       // [x_1; ..; x_n]
  Eigen::MatrixXd jointCovariance() const;  // Lambda assembled from the robots' rows (O(n^2), for tests)

 private:
  std::vector<DistributedRobot> robots_;
  std::vector<ColumnTerm> columns_;
};

}  // namespace selfloc::coop
