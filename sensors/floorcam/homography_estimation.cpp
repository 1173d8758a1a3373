#include "sensors/floorcam/homography_estimation.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "engine/error.h"

namespace selfloc::floorcam {

void HomographyFitOptions::validate() const {
  if (max_iterations < 0) throw InvalidArgument("homography fit: max_iterations must be >= 0");
  if (!(relative_tolerance >= 0.0)) throw InvalidArgument("homography fit: relative_tolerance must be >= 0");
}

namespace {

// Hartley's normalization: centroid to the origin, mean distance sqrt(2).
Eigen::Matrix3d normalizer(const std::vector<Vec2>& p) {
  Vec2 c = Vec2::Zero();
  for (const auto& q : p) c += q;
  c /= static_cast<double>(p.size());
  double d = 0.0;
  for (const auto& q : p) d += (q - c).norm();
  d /= static_cast<double>(p.size());
  if (!(d > 0.0)) throw InvalidArgument("homography: all points coincide");
  const double s = std::sqrt(2.0) / d;
  Eigen::Matrix3d N;
  N << s, 0, -s * c.x(), 0, s, -s * c.y(), 0, 0, 1;
  return N;
}

void checkInput(const std::vector<Vec2>& plane, const std::vector<Vec2>& image) {
  if (plane.size() != image.size())
    throw InvalidArgument("homography: " + std::to_string(plane.size()) + " plane points but " +
                          std::to_string(image.size()) + " image points");
  if (plane.size() < 4)
    throw InvalidArgument("homography: needs at least 4 correspondences, got " + std::to_string(plane.size()));
  for (std::size_t i = 0; i < plane.size(); ++i)
    if (!plane[i].allFinite() || !image[i].allFinite())
      throw InvalidArgument("homography: correspondence " + std::to_string(i) + " is not finite");
}

Eigen::Matrix3d normalizeScale(Eigen::Matrix3d H) {
  if (std::abs(H(2, 2)) > 1e-12 * H.norm()) return H / H(2, 2);
  return H / H.norm();
}

}  // namespace

Eigen::Matrix3d homographyLeastSquares(const std::vector<Vec2>& plane, const std::vector<Vec2>& image) {
  checkInput(plane, image);
  const Eigen::Matrix3d Np = normalizer(plane), Ni = normalizer(image);
  const std::size_t n = plane.size();
  // At least 9 rows (a zero row for 4 points) so that the SVD has all nine singular values.
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(std::max<std::size_t>(2 * n, 9), 9);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d x = Np * Eigen::Vector3d(plane[i].x(), plane[i].y(), 1.0);
    const Eigen::Vector3d u = Ni * Eigen::Vector3d(image[i].x(), image[i].y(), 1.0);
    A.row(2 * i) << x.transpose(), 0, 0, 0, -u.x() * x.transpose();
    A.row(2 * i + 1) << 0, 0, 0, x.transpose(), -u.y() * x.transpose();
  }
  // The h minimizing |A h| with |h| = 1: the right singular vector of the smallest singular value.
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::VectorXd sv = svd.singularValues();
  // Exactly 8 constraints are needed; a second (near-)zero singular value means the points do not
  // determine the map (collinear).
  if (sv.size() < 9 || sv(7) <= 1e-9 * sv(0))
    throw InvalidArgument("homography: the points are degenerate (collinear), the map is not determined");
  const Eigen::VectorXd h = svd.matrixV().col(8);
  Eigen::Matrix3d Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  const Eigen::Matrix3d H = Ni.inverse() * Hn * Np;
  return normalizeScale(H);
}

std::vector<double> reprojectionErrors(const Eigen::Matrix3d& H, const std::vector<Vec2>& plane,
                                       const std::vector<Vec2>& image) {
  std::vector<double> e(plane.size());
  for (std::size_t i = 0; i < plane.size(); ++i) {
    const Eigen::Vector3d p = H * Eigen::Vector3d(plane[i].x(), plane[i].y(), 1.0);
    e[i] = p.z() == 0.0 ? std::numeric_limits<double>::infinity()
                        : (Vec2(p.x() / p.z(), p.y() / p.z()) - image[i]).norm();
  }
  return e;
}

namespace {
double squaredError(const Eigen::Matrix3d& H, const std::vector<Vec2>& plane, const std::vector<Vec2>& image) {
  double s = 0.0;
  for (double e : reprojectionErrors(H, plane, image)) s += e * e;
  return s;
}
}  // namespace

HomographyFit fitHomography(const std::vector<Vec2>& plane, const std::vector<Vec2>& image,
                            const HomographyFitOptions& options) {
  options.validate();
  HomographyFit fit;
  fit.H = homographyLeastSquares(plane, image);
  const std::size_t n = plane.size();
  // Levenberg-Marquardt over the 9 entries (the scale direction is left to the damping and removed by
  // renormalizing after each step), with Marquardt's diagonal scaling so metres and pixels mix well.
  double err = squaredError(fit.H, plane, image);
  double lambda = 1e-3;
  for (int it = 0; it < options.max_iterations && err > 0.0; ++it) {
    Eigen::Matrix<double, 9, 9> JtJ = Eigen::Matrix<double, 9, 9>::Zero();
    Eigen::Matrix<double, 9, 1> Jtr = Eigen::Matrix<double, 9, 1>::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d x(plane[i].x(), plane[i].y(), 1.0);
      const Eigen::Vector3d p = fit.H * x;
      const double iw = 1.0 / p.z(), u = p.x() * iw, v = p.y() * iw;
      Eigen::Matrix<double, 2, 9> J = Eigen::Matrix<double, 2, 9>::Zero();
      J.block<1, 3>(0, 0) = x.transpose() * iw;
      J.block<1, 3>(0, 6) = -u * iw * x.transpose();
      J.block<1, 3>(1, 3) = x.transpose() * iw;
      J.block<1, 3>(1, 6) = -v * iw * x.transpose();
      const Eigen::Vector2d r(u - image[i].x(), v - image[i].y());
      JtJ += J.transpose() * J;
      Jtr += J.transpose() * r;
    }
    bool improved = false;
    for (int tries = 0; tries < 10 && !improved; ++tries) {
      Eigen::Matrix<double, 9, 9> A = JtJ;
      for (int k = 0; k < 9; ++k) A(k, k) += lambda * std::max(JtJ(k, k), 1e-12);
      const Eigen::Matrix<double, 9, 1> step = A.ldlt().solve(-Jtr);
      Eigen::Matrix3d Hn = fit.H;
      for (int k = 0; k < 9; ++k) Hn(k / 3, k % 3) += step(k);
      Hn = normalizeScale(Hn);
      const double e2 = squaredError(Hn, plane, image);
      if (std::isfinite(e2) && e2 < err) {
        const double gain = (err - e2) / err;
        fit.H = Hn;
        err = e2;
        lambda = std::max(lambda * 0.3, 1e-12);
        improved = true;
        fit.iterations = it + 1;
        if (gain < options.relative_tolerance) it = options.max_iterations;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
  }
  const auto e = reprojectionErrors(fit.H, plane, image);
  double s = 0.0;
  for (double v : e) {
    s += v * v;
    fit.max_px = std::max(fit.max_px, v);
  }
  fit.rms_px = std::sqrt(s / static_cast<double>(n));
  return fit;
}

}  // namespace selfloc::floorcam
