#include "engine/localization/pose_ekf.h"

#include <Eigen/Dense>
#include <cmath>
#include <string>

#include "engine/error.h"

namespace selfloc {

void OdometryNoise::validate() const {
  auto nonneg = [](double v, const char* name) {
    if (!(v >= 0.0) || !std::isfinite(v))
      throw InvalidArgument(std::string("OdometryNoise.") + name + " must be finite and >= 0, got " +
                            std::to_string(v));
  };
  nonneg(trans_sigma_per_m, "trans_sigma_per_m");
  nonneg(rot_sigma_per_m, "rot_sigma_per_m");
  nonneg(rot_sigma_per_rad, "rot_sigma_per_rad");
  nonneg(trans_sigma_floor_m, "trans_sigma_floor_m");
  nonneg(rot_sigma_floor_rad, "rot_sigma_floor_rad");
  if (trans_sigma_floor_m <= 0.0 || rot_sigma_floor_rad <= 0.0)
    throw InvalidArgument("OdometryNoise floors (trans_sigma_floor_m, rot_sigma_floor_rad) must be > 0");
}

Eigen::Matrix3d incrementCovariance(const Pose2& u, const OdometryNoise& n) {
  const double d = std::hypot(u.x, u.y);
  const double st = n.trans_sigma_floor_m + n.trans_sigma_per_m * d;
  const double sr = n.rot_sigma_floor_rad + n.rot_sigma_per_m * d + n.rot_sigma_per_rad * std::abs(u.theta);
  return Eigen::Vector3d(st * st, st * st, sr * sr).asDiagonal();
}

PoseEkfState predictPose(const PoseEkfState& s, const Pose2& u, const Eigen::Matrix3d& Q) {
  const double c = std::cos(s.mean.z()), sn = std::sin(s.mean.z());
  PoseEkfState out;
  out.mean = {s.mean.x() + c * u.x - sn * u.y, s.mean.y() + sn * u.x + c * u.y, wrapAngle(s.mean.z() + u.theta)};
  Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
  F(0, 2) = -sn * u.x - c * u.y;
  F(1, 2) = c * u.x - sn * u.y;
  Eigen::Matrix3d G = Eigen::Matrix3d::Identity();
  G.topLeftCorner<2, 2>() << c, -sn, sn, c;
  out.cov = F * s.cov * F.transpose() + G * Q * G.transpose();
  out.cov = 0.5 * (out.cov + out.cov.transpose());
  return out;
}

PointObservationModel observePoint(const Eigen::Vector3d& pose, const Vec2& L) {
  const double dx = L.x() - pose.x(), dy = L.y() - pose.y();
  const double q = dx * dx + dy * dy;
  PointObservationModel m;
  m.range_m = std::sqrt(q);
  m.bearing_rad = wrapAngle(std::atan2(dy, dx) - pose.z());
  if (q > 0.0) {
    m.H_bearing << dy / q, -dx / q, -1.0;
    m.H_range << -dx / m.range_m, -dy / m.range_m, 0.0;
  }
  return m;
}

PointInnovation pointInnovation(const PoseEkfState& s, const Vec2& L, const PointMeasurement& z) {
  const PointObservationModel m = observePoint(s.mean, L);
  const int n = z.range_m ? 2 : 1;
  PointInnovation in;
  in.nu.resize(n);
  in.H.resize(n, 3);
  PointInnovation::Mat R = PointInnovation::Mat::Zero(n, n);
  in.nu(0) = wrapAngle(z.bearing_rad - m.bearing_rad);
  in.H.row(0) = m.H_bearing;
  R(0, 0) = z.bearing_sigma_rad * z.bearing_sigma_rad;
  if (z.range_m) {
    in.nu(1) = *z.range_m - m.range_m;
    in.H.row(1) = m.H_range;
    R(1, 1) = z.range_sigma_m * z.range_sigma_m;
  }
  in.S = in.H * s.cov * in.H.transpose() + R;
  in.mahalanobis2 = in.nu.dot(in.S.ldlt().solve(in.nu));
  return in;
}

PoseEkfState applyInnovation(const PoseEkfState& s, const PointInnovation& in) {
  // K = P H^T S^-1, R recovered from S so the Joseph form needs no second argument.
  const Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, 2> PHt = s.cov * in.H.transpose();
  const Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, 2> K = in.S.ldlt().solve(PHt.transpose()).transpose();
  const PointInnovation::Mat R = in.S - in.H * PHt;
  PoseEkfState out;
  out.mean = s.mean + K * in.nu;
  out.mean.z() = wrapAngle(out.mean.z());
  const Eigen::Matrix3d IKH = Eigen::Matrix3d::Identity() - K * in.H;
  out.cov = IKH * s.cov * IKH.transpose() + K * R * K.transpose();
  out.cov = 0.5 * (out.cov + out.cov.transpose());
  return out;
}

double chiSquareGate(int dof, double p) {
  if (!(p > 0.0 && p < 1.0)) throw InvalidArgument("chi-square gate probability must be in (0, 1), got " + std::to_string(p));
  if (dof == 2) return -2.0 * std::log1p(-p);
  if (dof != 1) throw InvalidArgument("chi-square gate: dof must be 1 or 2, got " + std::to_string(dof));
  // P(chi2_1 <= x) = erf(sqrt(x / 2)): invert by bisection (monotone, 200 halvings reach double precision).
  double lo = 0.0, hi = 1e3;
  for (int i = 0; i < 200 && hi - lo > 1e-14 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (std::erf(std::sqrt(0.5 * mid)) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace selfloc
