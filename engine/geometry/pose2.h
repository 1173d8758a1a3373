#pragma once
// SE(2) poses. Frames follow REP-103 (x forward, y left, counter-clockwise angles). Composition reads
// right to left as frames: T_ab * T_bc = T_ac, and T_ab.apply(p_b) = p_a.
#include <Eigen/Core>
#include <cmath>
#include <numbers>

namespace selfloc {

using Vec2 = Eigen::Vector2d;

// Wraps an angle to (-pi, pi].
inline double wrapAngle(double a) {
  a = std::remainder(a, 2.0 * std::numbers::pi);  // [-pi, pi]
  return a <= -std::numbers::pi ? a + 2.0 * std::numbers::pi : a;
}

inline double degToRad(double d) { return d * std::numbers::pi / 180.0; }
inline double radToDeg(double r) { return r * 180.0 / std::numbers::pi; }

struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;  // radians, kept in (-pi, pi] by every operation below

  Pose2() = default;
  Pose2(double x_, double y_, double theta_) : x(x_), y(y_), theta(wrapAngle(theta_)) {}

  Vec2 translation() const { return {x, y}; }
  Vec2 apply(const Vec2& p) const {
    const double c = std::cos(theta), s = std::sin(theta);
    return {c * p.x() - s * p.y() + x, s * p.x() + c * p.y() + y};
  }
  // Rotates a direction (no translation).
  Vec2 rotate(const Vec2& v) const {
    const double c = std::cos(theta), s = std::sin(theta);
    return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
  }
  Pose2 operator*(const Pose2& o) const {
    const Vec2 t = apply(o.translation());
    return {t.x(), t.y(), theta + o.theta};
  }
  Pose2 inverse() const {
    const double c = std::cos(theta), s = std::sin(theta);
    return {-c * x - s * y, s * x - c * y, -theta};
  }
};

// A pose ready to move many points: its sine and cosine taken once. The same arithmetic as
// Pose2::apply and Pose2::rotate, so the same bits, without two transcendental calls a point (the
// inner loops of the measure, the refinements and the free-space counts).
struct PoseApplier {
  explicit PoseApplier(const Pose2& T) : c(std::cos(T.theta)), s(std::sin(T.theta)), x(T.x), y(T.y) {}
  Vec2 operator()(const Vec2& p) const { return {c * p.x() - s * p.y() + x, s * p.x() + c * p.y() + y}; }
  Vec2 rotate(const Vec2& v) const { return {c * v.x() - s * v.y(), s * v.x() + c * v.y()}; }
  double c, s, x, y;
};

// Relative pose T_ij = g_i^-1 * g_j: the pose of j in the frame of i.
inline Pose2 relativePose(const Pose2& g_i, const Pose2& g_j) { return g_i.inverse() * g_j; }

// Translation and rotation error of an estimate against the truth: E = truth^-1 * estimate.
struct PoseError {
  double trans = 0.0;  // metres
  double rot = 0.0;    // radians, >= 0
};
inline PoseError poseError(const Pose2& truth, const Pose2& estimate) {
  const Pose2 e = truth.inverse() * estimate;
  return {std::hypot(e.x, e.y), std::abs(e.theta)};
}

}  // namespace selfloc
