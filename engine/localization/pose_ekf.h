#pragma once
// An extended Kalman filter over a planar pose (x, y, theta) in a map frame, corrected by the bearing
// (and, where known, the distance) of known map points seen from the robot. Sensor-independent: the
// omnidirectional camera's vertical edges (paper section 3.3) are one user, any bearing sensor another.
// Pure functions on a small value type, so each step can be checked in isolation.
#include <Eigen/Core>
#include <optional>

#include "engine/geometry/pose2.h"

namespace selfloc {

struct PoseEkfState {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();  // x (m), y (m), theta (rad, wrapped)
  Eigen::Matrix3d cov = Eigen::Matrix3d::Identity();

  Pose2 pose() const { return {mean.x(), mean.y(), mean.z()}; }
  static PoseEkfState at(const Pose2& p, const Eigen::Matrix3d& cov) {
    PoseEkfState s;
    s.mean = {p.x, p.y, p.theta};
    s.cov = cov;
    return s;
  }
};

// Odometry noise: the standard deviation of an increment's error grows with its length and its turn.
struct OdometryNoise {
  double trans_sigma_per_m = 0.05;     // along-track and lateral error per metre driven
  double rot_sigma_per_m = 0.035;      // heading error (rad) per metre driven (yaw drift)
  double rot_sigma_per_rad = 0.05;     // heading error per radian turned (scale of the turn)
  double trans_sigma_floor_m = 0.002;  // per increment, so that standing still keeps P positive definite
  double rot_sigma_floor_rad = 0.001;
  void validate() const;  // all >= 0, floors > 0; InvalidArgument naming the field otherwise
};

// Covariance of an odometry increment (dx, dy, dtheta) in the robot frame at its start.
Eigen::Matrix3d incrementCovariance(const Pose2& increment, const OdometryNoise& noise);

// Prediction: the pose composed with `increment` (the new robot frame in the old one) whose error has
// covariance `increment_cov`; first order in the increment's noise.
PoseEkfState predictPose(const PoseEkfState& s, const Pose2& increment, const Eigen::Matrix3d& increment_cov);

// The bearing (rad, robot frame, counter-clockwise from forward, wrapped) and the distance of map point
// `landmark` from `pose`, with their rows of the Jacobian against (x, y, theta).
struct PointObservationModel {
  double bearing_rad = 0.0;
  double range_m = 0.0;
  Eigen::RowVector3d H_bearing = Eigen::RowVector3d::Zero();
  Eigen::RowVector3d H_range = Eigen::RowVector3d::Zero();
};
PointObservationModel observePoint(const Eigen::Vector3d& pose, const Vec2& landmark);

// A measurement of one map point: its bearing and, where the sensor gives it, its distance.
struct PointMeasurement {
  double bearing_rad = 0.0;
  double bearing_sigma_rad = 0.01;
  std::optional<double> range_m;
  double range_sigma_m = 0.05;
};

// The innovation of a measurement against a landmark (1 or 2 rows: bearing, then range), its covariance
// S = H P H^T + R and the squared Mahalanobis distance nu^T S^-1 nu.
struct PointInnovation {
  using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 2, 1>;
  using Mat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 2, 2>;
  using Jac = Eigen::Matrix<double, Eigen::Dynamic, 3, 0, 2, 3>;
  Vec nu;
  Mat S;
  Jac H;
  double mahalanobis2 = 0.0;
  int dof() const { return static_cast<int>(nu.size()); }
};
PointInnovation pointInnovation(const PoseEkfState& s, const Vec2& landmark, const PointMeasurement& z);

// Kalman update with an innovation computed at `s` (Joseph form, so P stays symmetric positive
// definite); the heading is wrapped afterwards.
PoseEkfState applyInnovation(const PoseEkfState& s, const PointInnovation& in);

// The chi-square quantile for 1 or 2 degrees of freedom at `probability` in (0, 1): the gate that a
// consistent measurement passes with that probability. InvalidArgument otherwise.
double chiSquareGate(int dof, double probability);

}  // namespace selfloc
