#include "engine/vision/floor_projection.h"

#include <Eigen/LU>
#include <cmath>
#include <string>

#include "engine/error.h"

namespace selfloc::vision {

void FloorCalibration::validate() const {
  if (image_width <= 0 || image_height <= 0)
    throw InvalidArgument("floor calibration: image size must be positive, got " + std::to_string(image_width) +
                          " x " + std::to_string(image_height));
  for (int k = 0; k < 12; ++k)
    if (!std::isfinite(M(k / 4, k % 4)))
      throw InvalidArgument("floor calibration: M entry m" + std::to_string(k + 1) + " is not finite");
  for (int r = 0; r < 3; ++r)
    if (M(r, 2) != 0.0)
      throw InvalidArgument("floor calibration: m" + std::to_string(4 * r + 3) +
                            " must be 0 (the calibration points lie on the floor, z_S = 0)");
  if (!(M(2, 3) > 0.0))
    throw InvalidArgument("floor calibration: m12 must be positive (CAMERA.md scales M so that m12 = 1)");
  if (!std::isfinite(T.alpha_rad) || !std::isfinite(T.dx_m) || !std::isfinite(T.dy_m))
    throw InvalidArgument("floor calibration: T has a non-finite entry");
  if (std::abs(floorHomography(M).determinant()) < 1e-300)
    throw InvalidArgument("floor calibration: the floor part of M is singular");
}

Eigen::Matrix3d floorHomography(const Matrix34& M) {
  Eigen::Matrix3d H;
  H.col(0) = M.col(0);
  H.col(1) = M.col(1);
  H.col(2) = M.col(3);
  return H;
}

Matrix34 cameraMatrixFromHomography(const Eigen::Matrix3d& H) {
  if (H(2, 2) == 0.0 || !std::isfinite(H(2, 2)))
    throw InvalidArgument("floor homography: H(2, 2) is 0, cannot scale M so that m12 = 1");
  const Eigen::Matrix3d Hn = H / H(2, 2);
  Matrix34 M = Matrix34::Zero();
  M.col(0) = Hn.col(0);
  M.col(1) = Hn.col(1);
  M.col(3) = Hn.col(2);
  return M;
}

namespace {
// T^-1 of eq. 5 on the floor, as a 3 x 3 acting on (x, y, 1).
Eigen::Matrix3d inverseFloorTransform(const FloorTransform& T) {
  const Pose2 inv = T.pose().inverse();
  const double c = std::cos(inv.theta), s = std::sin(inv.theta);
  Eigen::Matrix3d A;
  A << c, -s, inv.x, s, c, inv.y, 0, 0, 1;
  return A;
}
}  // namespace

Eigen::Matrix3d robotFloorToPixel(const FloorCalibration& c) {
  return floorHomography(c.M) * inverseFloorTransform(c.T);  // eq. 6
}

std::optional<Vec2> projectToPixel(const FloorCalibration& c, const Vec2& p_robot) {
  const Eigen::Vector3d q = robotFloorToPixel(c) * Eigen::Vector3d(p_robot.x(), p_robot.y(), 1.0);  // eq. 6
  if (!(q.z() > 0.0)) return std::nullopt;
  return Vec2(q.x() / q.z(), q.y() / q.z());
}

namespace {
// Eq. 7 solves the two linear equations u w' = u', v w' = v' for the floor point (x_S, y_S) of S (the
// paper's S and D); written here as Cramer's rule on the same 2 x 2 system.
struct FloorSolution {
  Vec2 p_s = Vec2::Zero();
  bool in_front = false;  // w' > 0 at the solution: the ray meets the floor ahead of the camera
};
FloorSolution solveFloorS(const Matrix34& M, const Vec2& uv) {
  const double u = uv.x(), v = uv.y();
  const double m1 = M(0, 0), m2 = M(0, 1), m4 = M(0, 3);
  const double m5 = M(1, 0), m6 = M(1, 1), m8 = M(1, 3);
  const double m9 = M(2, 0), m10 = M(2, 1), m12 = M(2, 3);
  // (m1 - u m9) x + (m2 - u m10) y = u m12 - m4
  // (m5 - v m9) x + (m6 - v m10) y = v m12 - m8
  const double a = m1 - u * m9, b = m2 - u * m10, e = u * m12 - m4;
  const double c = m5 - v * m9, d = m6 - v * m10, f = v * m12 - m8;
  const double det = a * d - b * c;
  FloorSolution s;
  if (det == 0.0) return s;  // the ray is parallel to the floor
  s.p_s = Vec2((e * d - b * f) / det, (a * f - e * c) / det);
  const double w = m9 * s.p_s.x() + m10 * s.p_s.y() + m12;
  s.in_front = s.p_s.allFinite() && w > 0.0;
  return s;
}
}  // namespace

std::optional<Vec2> pixelToFloor(const FloorCalibration& c, const Vec2& uv) {
  const FloorSolution s = solveFloorS(c.M, uv);
  if (!s.in_front) return std::nullopt;
  return c.T.pose().apply(s.p_s);  // eq. 8: x = T (S, D, 0, 1)
}

Vec2 pixelToFloorClipped(const FloorCalibration& c, const Vec2& uv, double max_range_m, bool* clipped) {
  if (!(max_range_m > 0.0)) throw InvalidArgument("pixelToFloorClipped: max_range_m must be > 0");
  if (clipped) *clipped = false;
  const Eigen::Vector3d p = robotFloorToPixel(c).inverse() * Eigen::Vector3d(uv.x(), uv.y(), 1.0);
  // p is the homogeneous robot-frame floor point; w' = 1 / p.z (see projectToPixel), so p.z > 0 in
  // front of the camera. At the horizon p.z -> 0+ and the point runs off along (p.x, p.y): beyond it,
  // that direction is still the one the pixel looks along, so it is the one clipped.
  Vec2 dir(p.x(), p.y());
  if (p.z() > 0.0) {
    const Vec2 q = dir / p.z();
    if (q.allFinite() && q.norm() <= max_range_m) return q;
  }
  if (clipped) *clipped = true;
  const double n = dir.norm();
  if (!(n > 0.0) || !std::isfinite(n)) return Vec2(max_range_m, 0.0);
  return dir / n * max_range_m;
}

}  // namespace selfloc::vision
