// Triangulation of vertical edges (sensors/omni/triangulation.h, paper eqs. 13-20) and the section 3.3
// choice of reference edges.
#include "sensors/omni/triangulation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "engine/error.h"

namespace selfloc::omni {
namespace {

double azimuthOf(const Pose2& robot, const Vec2& p_world) {
  const Vec2 p = robot.inverse().apply(p_world);
  return std::atan2(p.y(), p.x());
}

TEST(OmniTriangulation, Eq18FromTwoExactAzimuthsIsExact) {
  // Robot frame at t1: the edge at (X1, Y1). The robot translates by (dx, dy) without rotating, so the
  // edge moves by U = -dx, V = -dy relative to it (eqs. 19-20).
  const Vec2 P(2.5, 1.2);
  const Vec2 d2(0.4, 0.1), d3(1.1, -0.2);
  const double q2 = std::atan2(P.y() - d2.y(), P.x() - d2.x());
  const double q3 = std::atan2(P.y() - d3.y(), P.x() - d3.x());
  const auto X = triangulateEq18(q2, q3, -d2.x(), -d2.y(), -d3.x(), -d3.y());
  ASSERT_TRUE(X);
  EXPECT_NEAR(X->x(), P.x(), 1e-12);
  EXPECT_NEAR(X->y(), P.y(), 1e-12);
  // tg q2 = tg q3: parallel rays fix nothing.
  EXPECT_FALSE(triangulateEq18(0.3, 0.3, -0.1, 0.0, -0.5, 0.0));
}

TEST(OmniTriangulation, TwoViewsWithRotationAreExactAndAgreeWithEq18WithoutIt) {
  const Vec2 P(-1.0, 3.0);
  const Pose2 a(0.2, -0.1, 0.4), b(1.3, 0.5, -0.9);
  const auto r = triangulate({{a, azimuthOf(a, P)}, {b, azimuthOf(b, P)}});
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->point.x(), P.x(), 1e-12);
  EXPECT_NEAR(r->point.y(), P.y(), 1e-12);
  EXPECT_LT(r->rms_residual_rad, 1e-12);

  // No rotation, frame of t1 = views at (0,0,0), (dx2, dy2, 0), (dx3, dy3, 0): eq. 18 on t2 and t3.
  const Pose2 v2(0.5, 0.0, 0.0), v3(1.2, 0.1, 0.0);
  const auto g = triangulate({{v2, azimuthOf(v2, P)}, {v3, azimuthOf(v3, P)}});
  const auto e = triangulateEq18(azimuthOf(v2, P), azimuthOf(v3, P), -0.5, 0.0, -1.2, -0.1);
  ASSERT_TRUE(g && e);
  EXPECT_NEAR(g->point.x(), e->x(), 1e-12);
  EXPECT_NEAR(g->point.y(), e->y(), 1e-12);
}

TEST(OmniTriangulation, LeastSquaresOverManyExactViewsIsExact) {
  const Vec2 P(3.0, 1.5);
  std::vector<BearingView> views;
  for (int k = 0; k < 20; ++k) {
    const Pose2 p(0.1 * k, 0.02 * k * k * 0.1, 0.05 * k - 0.4);
    views.push_back({p, azimuthOf(p, P)});
  }
  const auto r = triangulate(views);
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->point.x(), P.x(), 1e-10);
  EXPECT_NEAR(r->point.y(), P.y(), 1e-10);
}

TEST(OmniTriangulation, MoreViewsShrinkTheErrorAndTheCovarianceIsCalibrated) {
  // Noisy azimuths: the error over many trials is what the covariance says (within 25%), and 40 views
  // beat 2 of the same drive.
  const Vec2 P(2.0, 1.0);
  const double sigma = 0.01;
  std::mt19937 rng(11);
  std::normal_distribution<double> N(0.0, sigma);
  TriangulationOptions o;
  o.azimuth_sigma_rad = sigma;
  double err2_many = 0.0, err2_two = 0.0, predicted = 0.0;
  const int trials = 300;
  for (int t = 0; t < trials; ++t) {
    std::vector<BearingView> many, two;
    for (int k = 0; k < 40; ++k) {
      const Pose2 p(0.04 * k, 0.0, 0.0);
      many.push_back({p, azimuthOf(p, P) + N(rng)});
    }
    two = {many.front(), many.back()};
    const auto a = triangulate(many, o), b = triangulate(two, o);
    ASSERT_TRUE(a && b);
    err2_many += (a->point - P).squaredNorm();
    err2_two += (b->point - P).squaredNorm();
    predicted += a->cov.trace();
  }
  EXPECT_LT(err2_many, 0.5 * err2_two);
  EXPECT_NEAR(err2_many / predicted, 1.0, 0.25);
}

TEST(OmniTriangulation, DegenerateViewsAreRejected) {
  const Vec2 P(4.0, 0.0);
  // Driving straight at the edge: no parallax.
  const Pose2 a(0, 0, 0), b(1, 0, 0);
  EXPECT_FALSE(triangulate({{a, azimuthOf(a, P)}, {b, azimuthOf(b, P)}}));
  EXPECT_FALSE(triangulate({{a, 0.3}}));
  // Rays that meet only behind the robots.
  EXPECT_FALSE(triangulate({{Pose2(0, 0, 0), 0.3}, {Pose2(1, 0, 0), 0.2}}));
}

TEST(OmniReferenceSelection, PersistentNearLateralAndSpreadInAzimuth) {
  const double d = std::numbers::pi / 180.0;
  std::vector<ReferenceCandidate> c = {
      {90 * d, 1.5, 10},   // 0: fairly near, lateral
      {5 * d, 1.0, 10},    // 1: near, ahead
      {95 * d, 4.0, 10},   // 2: far, lateral, same sector as 0
      {-90 * d, 2.0, 10},  // 3: lateral on the other side
      {-170 * d, 1.0, 1},  // 4: not persistent
      {100 * d, 0.8, 10},  // 5: nearest, same sector as 0
  };
  ReferenceSelectionOptions o;
  o.sectors = 8;
  o.min_age_frames = 2;
  o.max_references = 3;
  const auto s = selectReferenceEdges(c, 0.0, o);
  ASSERT_EQ(s.size(), 3u);
  // Round 1 offers the best of each sector (5 before 3 before 1, since 1 is ahead); 0 and 2 would be a
  // second edge of a sector already served.
  EXPECT_EQ(s[0], 5u);
  EXPECT_EQ(s[1], 3u);
  EXPECT_EQ(s[2], 1u);
  o.max_references = 10;
  const auto all = selectReferenceEdges(c, 0.0, o);
  EXPECT_EQ(all.size(), 5u);  // all but the young one
  EXPECT_EQ(all[3], 0u);      // round 2: the second of the crowded sector, then the third
  EXPECT_EQ(all[4], 2u);
  EXPECT_GT(referenceScore(c[0], 0.0, o), referenceScore(c[1], 0.0, o));
  // Standing still, only the distance counts.
  EXPECT_DOUBLE_EQ(referenceScore(c[1], std::nullopt, o), referenceScore(c[4], std::nullopt, o));
  EXPECT_GT(referenceScore(c[5], std::nullopt, o), referenceScore(c[0], std::nullopt, o));
  o.sectors = 0;
  EXPECT_THROW(selectReferenceEdges(c, 0.0, o), InvalidArgument);
}

}  // namespace
}  // namespace selfloc::omni
