#pragma once
// Measurements of cooperative localization (paper section 5) and the odometry that moves a robot
// between them. Every model is linearized at the current estimates: z ~ h(x_i, x_j) + h_i dx_i +
// h_j dx_j + w, with h_i, h_j the m x 3 Jacobians (m <= 3) of the reading with respect to the poses
// x = (X, Y, theta) of the measuring robot i and of the robot j it observes (none for a landmark).
#include <Eigen/Core>
#include <array>
#include <string>

#include "engine/geometry/pose2.h"

namespace selfloc::coop {

inline constexpr int kNoRobot = -1;
inline constexpr int kMaxRows = 3;  // the largest reading: a relative pose

using PoseVec = Eigen::Vector3d;  // (X [m], Y [m], theta [rad]) of one robot in the map frame
using Mat3 = Eigen::Matrix3d;
using MeasVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxRows, 1>;                // m
using MeasMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxRows, kMaxRows>;  // m x m
using MeasJac = Eigen::Matrix<double, Eigen::Dynamic, 3, 0, kMaxRows, 3>;              // m x 3

enum class MeasurementKind {
  RangeToBody,           // robot i's laser -> robot j's circular body, along a known direction (m = 1)
  Bearing,               // direction of robot j's centre seen from robot i, in i's frame (m = 1)
  RelativePose,          // T_ij = g_i^-1 g_j: (x, y, theta) of robot j in robot i's frame (m = 3)
  LandmarkRangeBearing,  // range and bearing from robot i to a mapped point landmark (m = 2)
};
const char* kindName(MeasurementKind kind);

struct Measurement {
  MeasurementKind kind = MeasurementKind::RangeToBody;
  int robot_i = 0;         // the measuring robot
  int robot_j = kNoRobot;  // the robot observed (kNoRobot for a landmark)
  MeasVec z;               // the reading (metres, radians)
  MeasMat noise;           // its covariance R (symmetric positive definite), m x m
  // RangeToBody: the laser's pose on robot i, the ray's direction in the laser frame, and the radius of
  // robot j's body (a circle centred on robot j's origin, as the paper's example).
  Pose2 sensor_in_robot;
  double direction_rad = 0.0;
  double body_radius_m = 0.0;
  // LandmarkRangeBearing: the landmark's position in the map frame.
  Vec2 landmark = Vec2::Zero();

  int rows() const;  // m
  // Throws InvalidArgument (naming the measurement) for a robot index outside [0, robots), robot_j ==
  // robot_i, a robot_j given for a landmark or missing for the others, a reading of the wrong size, a
  // non-finite value, a noise that is not symmetric positive definite, or a non-positive body radius.
  void validate(int robots) const;
  std::string describe() const;  // "range robot 1 -> robot 2", for error messages
};

Measurement rangeToBody(int robot_i, int robot_j, double range_m, double sigma_m, const Pose2& sensor_in_robot,
                        double direction_rad, double body_radius_m);
Measurement bearing(int robot_i, int robot_j, double bearing_rad, double sigma_rad);
Measurement relativePose(int robot_i, int robot_j, const Pose2& T_ij, const Mat3& covariance);
Measurement landmarkRangeBearing(int robot_i, const Vec2& landmark, double range_m, double bearing_rad,
                                 double sigma_range_m, double sigma_bearing_rad);

// The reading a measurement predicts at the poses x_i, x_j (x_j ignored for a landmark). Throws
// InvalidArgument when the model is undefined there: the ray misses robot j's body (or starts inside
// it), or the two positions coincide.
MeasVec predictReading(const Measurement& m, const PoseVec& x_i, const PoseVec& x_j);

struct Linearization {
  MeasVec predicted;   // h(x_i, x_j)
  MeasVec innovation;  // z - h(x_i, x_j), angular components wrapped to (-pi, pi]
  MeasJac h_i, h_j;    // d h / d x_i, d h / d x_j (h_j zero for a landmark)
};
// Analytic Jacobians (tests hold them against central differences). Same errors as predictReading.
Linearization linearize(const Measurement& m, const PoseVec& x_i, const PoseVec& x_j);

// Which components of a kind's reading are angles (their differences are wrapped).
std::array<bool, kMaxRows> angularComponents(MeasurementKind kind);

// An odometry reading between two instants: the increment (dx, dy, dtheta) in the robot frame at the
// first instant (the pose composes as g' = g * increment) and its covariance Q, symmetric positive
// semi-definite (zero rows are allowed: a component with no noise, a robot standing still).
struct Odometry {
  Pose2 increment;
  Mat3 covariance = Mat3::Zero();
  void validate() const;  // InvalidArgument for a non-finite value or a Q that is not symmetric PSD
};

// The motion model g' = g * u and its Jacobians: F = d g' / d g and the process noise G Q G^T, G = d g' / d u.
struct MotionStep {
  PoseVec pose;  // theta wrapped
  Mat3 F;
  Mat3 process_noise;
};
MotionStep moveByOdometry(const PoseVec& pose, const Odometry& u);

PoseVec toVec(const Pose2& p);
Pose2 toPose(const PoseVec& v);

// Checks shared by the filters (InvalidArgument with `what` in the message).
void requireFinite(const Eigen::Ref<const Eigen::MatrixXd>& m, const std::string& what);
void requireCovariance(const Eigen::Ref<const Eigen::MatrixXd>& m, bool definite, const std::string& what);

}  // namespace selfloc::coop
