#include "engine/cooperative/measurements.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>

#include "engine/error.h"

namespace selfloc::coop {

const char* kindName(MeasurementKind kind) {
  switch (kind) {
    case MeasurementKind::RangeToBody: return "range";
    case MeasurementKind::Bearing: return "bearing";
    case MeasurementKind::RelativePose: return "relative-pose";
    case MeasurementKind::LandmarkRangeBearing: return "landmark";
  }
  return "?";
}

namespace {

int rowsOf(MeasurementKind kind) {
  switch (kind) {
    case MeasurementKind::RangeToBody:
    case MeasurementKind::Bearing: return 1;
    case MeasurementKind::LandmarkRangeBearing: return 2;
    case MeasurementKind::RelativePose: return 3;
  }
  return 0;
}

Vec2 perp(const Vec2& v) { return {-v.y(), v.x()}; }

}  // namespace

int Measurement::rows() const { return rowsOf(kind); }

std::string Measurement::describe() const {
  std::string s = std::string(kindName(kind)) + " measurement of robot " + std::to_string(robot_i);
  if (robot_j != kNoRobot) s += " -> robot " + std::to_string(robot_j);
  return s;
}

void requireFinite(const Eigen::Ref<const Eigen::MatrixXd>& m, const std::string& what) {
  if (!m.allFinite()) throw InvalidArgument(what + " has a non-finite value (NaN or infinity)");
}

void requireCovariance(const Eigen::Ref<const Eigen::MatrixXd>& m, bool definite, const std::string& what) {
  requireFinite(m, what);
  if (m.rows() != m.cols()) throw InvalidArgument(what + " is not square");
  const double scale = std::max(1.0, m.cwiseAbs().maxCoeff());
  if (((m - m.transpose()).cwiseAbs().maxCoeff()) > 1e-9 * scale)
    throw InvalidArgument(what + " is not symmetric");
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (m + m.transpose()), Eigen::EigenvaluesOnly);
  const double lo = eig.eigenvalues().minCoeff();
  if (definite ? !(lo > 0.0) : lo < -1e-12 * scale)
    throw InvalidArgument(what + " is not positive " + (definite ? "definite" : "semi-definite") +
                          " (smallest eigenvalue " + std::to_string(lo) + ")");
}

void Measurement::validate(int robots) const {
  const std::string what = describe();
  if (robot_i < 0 || robot_i >= robots)
    throw InvalidArgument(what + ": unknown measuring robot " + std::to_string(robot_i) + " (robots are 0.." +
                          std::to_string(robots - 1) + ")");
  if (kind == MeasurementKind::LandmarkRangeBearing) {
    if (robot_j != kNoRobot) throw InvalidArgument(what + ": a landmark measurement names no second robot");
  } else {
    if (robot_j < 0 || robot_j >= robots)
      throw InvalidArgument(what + ": unknown observed robot " + std::to_string(robot_j) + " (robots are 0.." +
                            std::to_string(robots - 1) + ")");
    if (robot_j == robot_i) throw InvalidArgument(what + ": a robot cannot observe itself");
  }
  const int m = rows();
  if (z.size() != m) throw InvalidArgument(what + ": the reading has " + std::to_string(z.size()) + " values, not " + std::to_string(m));
  if (noise.rows() != m || noise.cols() != m)
    throw InvalidArgument(what + ": the noise is not " + std::to_string(m) + " x " + std::to_string(m));
  requireFinite(z, what + ": the reading");
  requireCovariance(noise, true, what + ": the noise covariance");
  if (!std::isfinite(sensor_in_robot.x) || !std::isfinite(sensor_in_robot.y) || !std::isfinite(sensor_in_robot.theta) ||
      !std::isfinite(direction_rad) || !landmark.allFinite())
    throw InvalidArgument(what + ": a non-finite geometry parameter");
  if (kind == MeasurementKind::RangeToBody && !(body_radius_m > 0.0))
    throw InvalidArgument(what + ": the body radius must be > 0");
}

Measurement rangeToBody(int robot_i, int robot_j, double range_m, double sigma_m, const Pose2& sensor_in_robot,
                        double direction_rad, double body_radius_m) {
  Measurement m;
  m.kind = MeasurementKind::RangeToBody;
  m.robot_i = robot_i;
  m.robot_j = robot_j;
  m.z = MeasVec::Constant(1, range_m);
  m.noise = MeasMat::Constant(1, 1, sigma_m * sigma_m);
  m.sensor_in_robot = sensor_in_robot;
  m.direction_rad = direction_rad;
  m.body_radius_m = body_radius_m;
  return m;
}

Measurement bearing(int robot_i, int robot_j, double bearing_rad, double sigma_rad) {
  Measurement m;
  m.kind = MeasurementKind::Bearing;
  m.robot_i = robot_i;
  m.robot_j = robot_j;
  m.z = MeasVec::Constant(1, bearing_rad);
  m.noise = MeasMat::Constant(1, 1, sigma_rad * sigma_rad);
  return m;
}

Measurement relativePose(int robot_i, int robot_j, const Pose2& T_ij, const Mat3& covariance) {
  Measurement m;
  m.kind = MeasurementKind::RelativePose;
  m.robot_i = robot_i;
  m.robot_j = robot_j;
  m.z = toVec(T_ij);
  m.noise = covariance;
  return m;
}

Measurement landmarkRangeBearing(int robot_i, const Vec2& landmark, double range_m, double bearing_rad,
                                 double sigma_range_m, double sigma_bearing_rad) {
  Measurement m;
  m.kind = MeasurementKind::LandmarkRangeBearing;
  m.robot_i = robot_i;
  m.robot_j = kNoRobot;
  m.z.resize(2);
  m.z << range_m, bearing_rad;
  m.noise = MeasMat::Zero(2, 2);
  m.noise(0, 0) = sigma_range_m * sigma_range_m;
  m.noise(1, 1) = sigma_bearing_rad * sigma_bearing_rad;
  m.landmark = landmark;
  return m;
}

std::array<bool, kMaxRows> angularComponents(MeasurementKind kind) {
  switch (kind) {
    case MeasurementKind::RangeToBody: return {false, false, false};
    case MeasurementKind::Bearing: return {true, false, false};
    case MeasurementKind::RelativePose: return {false, false, true};
    case MeasurementKind::LandmarkRangeBearing: return {false, true, false};
  }
  return {false, false, false};
}

Linearization linearize(const Measurement& m, const PoseVec& x_i, const PoseVec& x_j) {
  Linearization L;
  const int rows = m.rows();
  L.predicted.resize(rows);
  L.h_i = MeasJac::Zero(rows, 3);
  L.h_j = MeasJac::Zero(rows, 3);
  const Vec2 p_i = x_i.head<2>();
  switch (m.kind) {
    case MeasurementKind::RangeToBody: {
      // Ray o + t d from the laser; robot j's body is |q - c| = r. The first hit is
      // t = b - sqrt(b^2 - q), b = d.w, q = |w|^2 - r^2, w = c - o.
      const double ci = std::cos(x_i.z()), si = std::sin(x_i.z());
      const Vec2 mount(ci * m.sensor_in_robot.x - si * m.sensor_in_robot.y,
                       si * m.sensor_in_robot.x + ci * m.sensor_in_robot.y);
      const Vec2 o = p_i + mount;
      const double phi = x_i.z() + m.sensor_in_robot.theta + m.direction_rad;
      const Vec2 d(std::cos(phi), std::sin(phi));
      const Vec2 w = x_j.head<2>() - o;
      const double b = d.dot(w), q = w.squaredNorm() - m.body_radius_m * m.body_radius_m;
      const double disc = b * b - q;
      if (!(q > 0.0))
        throw InvalidArgument(m.describe() + ": the laser is inside robot " + std::to_string(m.robot_j) + "'s body at the estimate");
      if (!(disc > 0.0) || !(b > 0.0))
        throw InvalidArgument(m.describe() + ": the ray misses robot " + std::to_string(m.robot_j) + "'s body at the estimate");
      const double sq = std::sqrt(disc);
      L.predicted(0) = b - sq;
      // dt = db (1 - b/sq) + dq / (2 sq), db = d.dw + w.dd, dq = 2 w.dw, dw = dc - do.
      const double k = 1.0 - b / sq;
      const Vec2 dt_dc = k * d + w / sq;
      L.h_j(0, 0) = dt_dc.x();
      L.h_j(0, 1) = dt_dc.y();
      L.h_i(0, 0) = -dt_dc.x();
      L.h_i(0, 1) = -dt_dc.y();
      const Vec2 do_dth = perp(mount), dd_dth = perp(d);
      const double db = -d.dot(do_dth) + w.dot(dd_dth), dq = -2.0 * w.dot(do_dth);
      L.h_i(0, 2) = k * db + dq / (2.0 * sq);
      break;
    }
    case MeasurementKind::Bearing: {
      const Vec2 v = x_j.head<2>() - p_i;
      const double r2 = v.squaredNorm();
      if (!(r2 > 0.0)) throw InvalidArgument(m.describe() + ": the two robots are at the same place at the estimate");
      L.predicted(0) = wrapAngle(std::atan2(v.y(), v.x()) - x_i.z());
      L.h_j(0, 0) = -v.y() / r2;
      L.h_j(0, 1) = v.x() / r2;
      L.h_i(0, 0) = v.y() / r2;
      L.h_i(0, 1) = -v.x() / r2;
      L.h_i(0, 2) = -1.0;
      break;
    }
    case MeasurementKind::RelativePose: {
      const double c = std::cos(x_i.z()), s = std::sin(x_i.z());
      const Vec2 v = x_j.head<2>() - p_i;
      const double zx = c * v.x() + s * v.y(), zy = -s * v.x() + c * v.y();
      L.predicted(0) = zx;
      L.predicted(1) = zy;
      L.predicted(2) = wrapAngle(x_j.z() - x_i.z());
      L.h_j(0, 0) = c;
      L.h_j(0, 1) = s;
      L.h_j(1, 0) = -s;
      L.h_j(1, 1) = c;
      L.h_j(2, 2) = 1.0;
      L.h_i(0, 0) = -c;
      L.h_i(0, 1) = -s;
      L.h_i(1, 0) = s;
      L.h_i(1, 1) = -c;
      L.h_i(0, 2) = zy;
      L.h_i(1, 2) = -zx;
      L.h_i(2, 2) = -1.0;
      break;
    }
    case MeasurementKind::LandmarkRangeBearing: {
      const Vec2 v = m.landmark - p_i;
      const double r2 = v.squaredNorm(), r = std::sqrt(r2);
      if (!(r2 > 0.0)) throw InvalidArgument(m.describe() + ": the robot is on the landmark at the estimate");
      L.predicted(0) = r;
      L.predicted(1) = wrapAngle(std::atan2(v.y(), v.x()) - x_i.z());
      L.h_i(0, 0) = -v.x() / r;
      L.h_i(0, 1) = -v.y() / r;
      L.h_i(1, 0) = v.y() / r2;
      L.h_i(1, 1) = -v.x() / r2;
      L.h_i(1, 2) = -1.0;
      break;
    }
  }
  const auto angular = angularComponents(m.kind);
  L.innovation = m.z - L.predicted;
  for (int r = 0; r < rows; ++r)
    if (angular[static_cast<std::size_t>(r)]) L.innovation(r) = wrapAngle(L.innovation(r));
  return L;
}

MeasVec predictReading(const Measurement& m, const PoseVec& x_i, const PoseVec& x_j) {
  return linearize(m, x_i, x_j).predicted;
}

void Odometry::validate() const {
  if (!std::isfinite(increment.x) || !std::isfinite(increment.y) || !std::isfinite(increment.theta))
    throw InvalidArgument("odometry: the increment has a non-finite value (NaN or infinity)");
  requireCovariance(covariance, false, "odometry: the increment covariance");
}

MotionStep moveByOdometry(const PoseVec& pose, const Odometry& u) {
  const double c = std::cos(pose.z()), s = std::sin(pose.z());
  const double dx = c * u.increment.x - s * u.increment.y, dy = s * u.increment.x + c * u.increment.y;
  MotionStep m;
  m.pose = PoseVec(pose.x() + dx, pose.y() + dy, wrapAngle(pose.z() + u.increment.theta));
  m.F = Mat3::Identity();
  m.F(0, 2) = -dy;
  m.F(1, 2) = dx;
  Mat3 G = Mat3::Identity();
  G(0, 0) = c;
  G(0, 1) = -s;
  G(1, 0) = s;
  G(1, 1) = c;
  m.process_noise = G * u.covariance * G.transpose();
  return m;
}

PoseVec toVec(const Pose2& p) { return {p.x, p.y, p.theta}; }
Pose2 toPose(const PoseVec& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace selfloc::coop
