// An open hall: no walls in range, the scans see pillars and, in every scan, people no other scan
// saw, so often fewer than half of a scan's returns agree with the previous scans wherever it is
// placed, and the segment matcher has nothing to go by (the maps carry no segments). The step check
// (IntegrateOptions::step_check, here without its free-space bound: the people put returns in
// space the other scans saw empty at any pose, as in the real hall) must still place the steps on
// what the scans share (the pillars) and never leave one worse than the odometry it would
// otherwise fall back to.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "engine/mapping/integrator.h"
#include "test_maps.h"

namespace selfloc {
namespace {

// A post of side 2c at (x, y), walked clockwise: seen from outside.
void addPost(std::vector<Segment>& s, double x, double y, double c) {
  s.push_back({{x - c, y - c}, {x - c, y + c}});
  s.push_back({{x - c, y + c}, {x + c, y + c}});
  s.push_back({{x + c, y + c}, {x + c, y - c}});
  s.push_back({{x + c, y - c}, {x - c, y - c}});
}

// Pillars on a 5 m grid, a little irregular so that no shift by a grid step matches as well.
std::vector<Segment> pillars() {
  std::vector<Segment> s;
  for (int i = -2; i <= 6; ++i)
    for (int j = -3; j <= 3; ++j) addPost(s, 5.0 * i + 0.3 * std::sin(1.7 * i + j), 5.0 * j + 2.5 + 0.3 * std::cos(i - 2.1 * j), 0.25);
  return s;
}

struct Hall {
  std::vector<Pose2> truth;
  std::vector<PartialMap> maps;  // free space only: the matcher's segments are no help here
  ScanOdometry odometry;
  std::vector<double> odometry_error;  // per step k (index k - 1): the odometry's translation error
};

constexpr int kPeople = 5;

Hall hall() {
  Hall h;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  const std::vector<Segment> fixed = pillars();
  for (int k = 0; k < 30; ++k) {
    // Along a gentle curve, 0.7 m a step.
    const Pose2 p(0.7 * k, 1.0 * std::sin(0.08 * k), 0.08 * std::cos(0.08 * k));
    h.truth.push_back(p);
    std::vector<Segment> seen = fixed;
    // People and stands: seen by this scan only, between 1 and 4 m ahead.
    for (int n = 0; n < kPeople; ++n) {
      const double a = 1.4 * u(rng), r = 2.5 + 1.5 * u(rng);
      const Vec2 q = p.apply(Vec2(r * std::cos(a), r * std::sin(a)));
      addPost(seen, q.x(), q.y(), 0.2);
    }
    PartialMap m;
    m.free_space = testing::castFreeSpace(seen, p);
    h.maps.push_back(m);
  }
  for (std::size_t k = 0; k + 1 < h.truth.size(); ++k) {
    const Pose2 tru = h.truth[k].inverse() * h.truth[k + 1];
    const Pose2 odo(tru.x + 0.06 * u(rng), tru.y + 0.06 * u(rng), tru.theta + degToRad(1.5) * u(rng));
    h.odometry.increments.push_back(odo);
    h.odometry.measured.push_back(true);
    h.odometry_error.push_back(std::hypot(odo.x - tru.x, odo.y - tru.y));
  }
  return h;
}

IntegrateOptions hallOptions(bool check) {
  IntegrateOptions o;
  o.step_check = check;
  o.check_max_conflict = 1.0;  // the people put returns in space the other scans saw empty at any pose
  o.loop_closure = false;  // the steps themselves are under test
  o.threads = 1;
  return o;
}

// Step k's translation error (scan k in scan k-1's frame, against the truth's).
double stepError(const Hall& h, const IntegrationResult& r, std::size_t k) {
  const Pose2 e = r.poses[k - 1].inverse() * r.poses[k];
  const Pose2 t = h.truth[k - 1].inverse() * h.truth[k];
  return std::hypot(e.x - t.x, e.y - t.y);
}

TEST(IntegrationHall, WithoutTheCheckTheStepsFallBack) {
  const Hall h = hall();
  const IntegrationResult r = integrate(h.maps, h.odometry, hallOptions(false));
  EXPECT_GT(r.fallbacks, h.truth.size() / 2) << "the scene must be as hard as the test says";
}

TEST(IntegrationHall, TheStepCheckPlacesTheStepsOnThePillars) {
  const Hall h = hall();
  const IntegrationResult r = integrate(h.maps, h.odometry, hallOptions(true));
  EXPECT_LE(r.fallbacks, 1u);
  EXPECT_GE(r.anchored, 10u);  // the steps the fractions would have dropped
  double sum = 0, sum_odometry = 0;
  for (std::size_t k = 1; k < h.truth.size(); ++k) {
    const double e = stepError(h, r, k);
    // Never worse than the odometry it would have kept ...
    EXPECT_LT(e, h.odometry_error[k - 1] + 0.01) << "step " << k;
    sum += e, sum_odometry += h.odometry_error[k - 1];
  }
  // ... and much better on the whole.
  EXPECT_LT(sum, 0.3 * sum_odometry);
}

}  // namespace
}  // namespace selfloc
