#include "engine/matching/refinement.h"

#include <Eigen/Dense>
#include <cmath>

#include "engine/error.h"

namespace selfloc {

void RefineOptions::validate() const {
  if (iterations < 0) throw InvalidArgument("refine iterations must be >= 0");
  if (!(min_eigen_ratio >= 0 && min_eigen_ratio < 1))
    throw InvalidArgument("refine min_eigen_ratio must be in [0, 1)");
  test.validate();
}

RefineResult refineTransform(const SegmentIndex& index, const std::vector<Segment>& m2,
                             const Pose2& T0, const RefineOptions& options,
                             EvaluationScratch& scratch) {
  const auto& m1 = index.segments();
  RefineResult result{T0, 0, 0, false};
  Pose2 T = T0;
  scratch.reset(m1.size());
  const SegmentTest test(options.test);
  for (int it = 0; it < options.iterations; ++it) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    std::size_t pairs = 0;
    double lever2 = 0.0, weight = 0.0;
    SegmentMatch m;
    for (const Segment& seg : m2) {
      const Segment q = seg.transformed(T);
      index.forEachNear(q, scratch.stamp, scratch.epoch, [&](std::uint32_t i) {
        if (!test(m1[i], q, m)) return;
        ++pairs;
        const Segment& s1 = m1[i];
        const Vec2 u = s1.unitDirection();
        const Vec2 n(-u.y(), u.x());
        // The two ends of the overlap, as points p of the moved M2 segment: residual = signed
        // distance to the M1 line. The step moves p to R(dth) p + dt, so dp/dth = perp(p).
        for (const auto& [t, d] : {std::pair{m.t_lo, m.d_lo}, std::pair{m.t_hi, m.d_hi}}) {
          const Vec2 p = s1.a + t * u + d * n;
          const Vec2 dR(-p.y(), p.x());
          const Eigen::Vector3d J(n.x(), n.y(), n.dot(dR));
          const double w = m.overlap;
          H += w * J * J.transpose();
          g += w * J * d;
          lever2 += w * p.squaredNorm();
          weight += w;
        }
      });
    }
    result.pairs = pairs;
    result.iterations = it + 1;
    // The plain step needs constraints in two independent directions plus rotation: check the
    // normal matrix is well conditioned before trusting it. The truncated step (min_eigen_ratio)
    // only needs a match: it leaves the directions the matches do not fix where they were, so a
    // corridor candidate whose walls are all parallel is still turned and moved across them rather
    // than kept a degree off as it came.
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(H);
    const bool degenerate =
        options.min_eigen_ratio > 0
            ? pairs == 0
            : pairs < 2 || eig.eigenvalues()(0) < 1e-6 * std::max(1.0, eig.eigenvalues()(2));
    if (degenerate) {
      if (it == 0) return result;  // degenerate from the start: keep T0
      break;
    }
    Eigen::Vector3d delta;
    if (options.min_eigen_ratio > 0) {
      // Solve in units where a radian weighs as much as a metre at the lever arm (floor 0.1 m), and
      // only along the directions the matches constrain.
      const double lever = weight > 0 ? std::max(0.1, std::sqrt(lever2 / weight)) : 1.0;
      const Eigen::Vector3d scale(1.0, 1.0, 1.0 / lever);
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(scale.asDiagonal() * H * scale.asDiagonal());
      const Eigen::Vector3d gs = scale.asDiagonal() * g;
      Eigen::Vector3d ds = Eigen::Vector3d::Zero();
      for (int k = 0; k < 3; ++k) {
        const double l = es.eigenvalues()(k);
        if (l > options.min_eigen_ratio * es.eigenvalues()(2))
          ds -= es.eigenvectors().col(k) * (es.eigenvectors().col(k).dot(gs) / l);
      }
      delta = scale.asDiagonal() * ds;
    } else {
      delta = -H.ldlt().solve(g);
    }
    // The step is a small motion applied on the left (in M1's frame): x' = R(dth) x + dt.
    const Pose2 step(delta(0), delta(1), delta(2));
    T = step * T;
    if (std::hypot(delta(0), delta(1)) < options.converged_translation &&
        std::abs(delta(2)) < options.converged_rotation)
      break;
  }
  result.T_1_2 = T;
  result.ok = true;
  return result;
}

}  // namespace selfloc
