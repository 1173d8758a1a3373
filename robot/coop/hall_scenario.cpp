#include "robot/coop/hall_scenario.h"

#include <chrono>
#include <cmath>
#include <random>

#include "engine/error.h"

namespace selfloc::coop {

void HallOptions::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) throw InvalidArgument(std::string("hall option ") + name + " must be > 0");
  };
  auto nonneg = [](double v, const char* name) {
    if (!(v >= 0.0) || !std::isfinite(v)) throw InvalidArgument(std::string("hall option ") + name + " must be >= 0");
  };
  if (robots < 1 || robots > 100000) throw InvalidArgument("hall option robots must be in [1, 100000]");
  if (steps < 1) throw InvalidArgument("hall option steps must be >= 1");
  positive(width_m, "width_m");
  positive(height_m, "height_m");
  positive(body_radius_m, "body_radius_m");
  nonneg(speed_m, "speed_m");
  if (!(measure_probability >= 0.0 && measure_probability <= 1.0))
    throw InvalidArgument("hall option measure_probability must be in [0, 1]");
  positive(max_range_m, "max_range_m");
  nonneg(odom_trans_noise, "odom_trans_noise");
  nonneg(odom_rot_noise, "odom_rot_noise");
  positive(odom_floor, "odom_floor");
  positive(range_sigma_m, "range_sigma_m");
  positive(bearing_sigma_rad, "bearing_sigma_rad");
  positive(relative_sigma_m, "relative_sigma_m");
  positive(relative_sigma_rad, "relative_sigma_rad");
  positive(landmark_range_sigma_m, "landmark_range_sigma_m");
  positive(landmark_bearing_sigma_rad, "landmark_bearing_sigma_rad");
  positive(initial_sigma_m, "initial_sigma_m");
  positive(initial_sigma_rad, "initial_sigma_rad");
}

namespace {

class Draw {
 public:
  explicit Draw(std::uint32_t seed) : rng_(seed) {}
  double gauss(double s) { return s * normal_(rng_); }
  double uniform(double a, double b) { return a + (b - a) * unit_(rng_); }
  bool chance(double p) { return unit_(rng_) < p; }
  int pick(int n) { return std::min(n - 1, static_cast<int>(unit_(rng_) * n)); }

 private:
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uniform_real_distribution<double> unit_{0.0, 1.0};
};

Mat3 diag3(double a, double b, double c) { return Eigen::Vector3d(a, b, c).asDiagonal(); }

}  // namespace

HallScenario makeHallScenario(const HallOptions& o) {
  o.validate();
  HallScenario s;
  s.options = o;
  const double W = o.width_m, H = o.height_m;
  s.walls = {{{0, 0}, {W, 0}}, {{W, 0}, {W, H}}, {{W, H}, {0, H}}, {{0, H}, {0, 0}}};
  // Pillars on a 3 x 2 grid, and the hall's four corners.
  for (int a = 1; a <= 3; ++a)
    for (int b = 1; b <= 2; ++b) s.landmarks.emplace_back(W * a / 4.0, H * b / 3.0);
  s.landmarks.insert(s.landmarks.end(), {Vec2(0, 0), Vec2(W, 0), Vec2(W, H), Vec2(0, H)});

  Draw draw(o.seed);
  const int n = o.robots;
  const double margin = 2.0 * o.body_radius_m;
  std::vector<PoseVec> pose(static_cast<std::size_t>(n));
  for (auto& p : pose) p = PoseVec(draw.uniform(margin, W - margin), draw.uniform(margin, H - margin), draw.uniform(-3.14, 3.14));
  for (const auto& p : pose) {
    s.initial_estimate.emplace_back(p.x() + draw.gauss(o.initial_sigma_m), p.y() + draw.gauss(o.initial_sigma_m),
                                    wrapAngle(p.z() + draw.gauss(o.initial_sigma_rad)));
    s.initial_covariance.push_back(diag3(o.initial_sigma_m * o.initial_sigma_m, o.initial_sigma_m * o.initial_sigma_m,
                                         o.initial_sigma_rad * o.initial_sigma_rad));
  }
  const Pose2 mount(0.15, 0.0, 0.0);  // the laser, 15 cm ahead of the robot's centre
  for (int t = 0; t < o.steps; ++t) {
    HallStep step;
    step.odometry.resize(static_cast<std::size_t>(n));
    if (t > 0) {
      for (int k = 0; k < n; ++k) {
        PoseVec& p = pose[static_cast<std::size_t>(k)];
        // Wander: a small random turn, and a turn toward the hall's centre near a wall.
        double turn = draw.gauss(0.15);
        const double cx = W / 2 - p.x(), cy = H / 2 - p.y();
        if (p.x() < 1.5 || p.x() > W - 1.5 || p.y() < 1.5 || p.y() > H - 1.5)
          turn += 0.5 * wrapAngle(std::atan2(cy, cx) - p.z());
        const Pose2 inc(o.speed_m, 0.0, turn);
        const double st = o.odom_trans_noise * o.speed_m + o.odom_floor;
        const double sr = o.odom_rot_noise * std::abs(turn) + o.odom_floor;
        Odometry u;
        u.increment = Pose2(inc.x + draw.gauss(st), draw.gauss(st * 0.5), inc.theta + draw.gauss(sr));
        u.covariance = diag3(st * st, 0.25 * st * st, sr * sr);
        step.odometry[static_cast<std::size_t>(k)] = u;
        p = toVec(toPose(p) * inc);
      }
    }
    for (int i = 0; i < n; ++i) {
      if (!draw.chance(o.measure_probability)) continue;
      const PoseVec& pi = pose[static_cast<std::size_t>(i)];
      // The candidates within range: pillars, and other robots' bodies.
      std::vector<int> near;
      for (int j = 0; j < n; ++j)
        if (j != i && (pose[static_cast<std::size_t>(j)] - pi).head<2>().norm() < o.max_range_m &&
            (pose[static_cast<std::size_t>(j)] - pi).head<2>().norm() > 3 * o.body_radius_m)
          near.push_back(j);
      std::vector<int> kinds;
      if (o.landmarks) kinds.push_back(0);
      if (!near.empty()) {
        if (o.ranges) kinds.push_back(1);
        if (o.bearings) kinds.push_back(2);
        if (o.relative_poses) kinds.push_back(3);
      }
      if (kinds.empty()) continue;
      const int kind = kinds[static_cast<std::size_t>(draw.pick(static_cast<int>(kinds.size())))];
      Measurement m;
      if (kind == 0) {
        int best = 0;
        double bd = 1e300;
        for (std::size_t l = 0; l < s.landmarks.size(); ++l) {
          const double d = (s.landmarks[l] - pi.head<2>()).norm();
          if (d < bd) bd = d, best = static_cast<int>(l);
        }
        m = landmarkRangeBearing(i, s.landmarks[static_cast<std::size_t>(best)], 0.0, 0.0, o.landmark_range_sigma_m,
                                 o.landmark_bearing_sigma_rad);
      } else {
        const int j = near[static_cast<std::size_t>(draw.pick(static_cast<int>(near.size())))];
        const PoseVec& pj = pose[static_cast<std::size_t>(j)];
        if (kind == 1) {
          // The laser ray that meets robot j's body: aimed at its centre, off by up to half its half-width.
          const Vec2 origin = toPose(pi).apply(mount.translation());
          const double dist = (pj.head<2>() - origin).norm();
          const double half = std::asin(std::min(1.0, o.body_radius_m / dist));
          const double dir = wrapAngle(std::atan2(pj.y() - origin.y(), pj.x() - origin.x()) - pi.z() +
                                       draw.uniform(-0.5, 0.5) * half);
          m = rangeToBody(i, j, 0.0, o.range_sigma_m, mount, dir, o.body_radius_m);
        } else if (kind == 2) {
          m = bearing(i, j, 0.0, o.bearing_sigma_rad);
        } else {
          m = relativePose(i, j, Pose2(), diag3(o.relative_sigma_m * o.relative_sigma_m,
                                                o.relative_sigma_m * o.relative_sigma_m,
                                                o.relative_sigma_rad * o.relative_sigma_rad));
        }
      }
      const PoseVec pj = m.robot_j == kNoRobot ? PoseVec::Zero() : pose[static_cast<std::size_t>(m.robot_j)];
      MeasVec z = predictReading(m, pi, pj);
      const auto angular = angularComponents(m.kind);
      for (int r = 0; r < z.size(); ++r) {
        z(r) += draw.gauss(std::sqrt(m.noise(r, r)));
        if (angular[static_cast<std::size_t>(r)]) z(r) = wrapAngle(z(r));
      }
      m.z = z;
      step.measurements.push_back(m);
    }
    s.truth.push_back(pose);
    s.steps.push_back(std::move(step));
  }
  return s;
}

namespace {
using Clock = std::chrono::steady_clock;
double usSince(Clock::time_point t0) { return std::chrono::duration<double, std::micro>(Clock::now() - t0).count(); }
}  // namespace

CentralizedRun runCentralized(const HallScenario& s, CentralizedFilter& filter) {
  CentralizedRun r;
  double us = 0.0;
  for (std::size_t t = 0; t < s.steps.size(); ++t) {
    const HallStep& step = s.steps[t];
    if (t > 0)
      for (int k = 0; k < filter.robots(); ++k) filter.predict(k, step.odometry[static_cast<std::size_t>(k)]);
    for (const Measurement& m : step.measurements) {
      try {
        const auto t0 = Clock::now();
        filter.update(m);
        us += usSince(t0);
        ++r.applied;
      } catch (const InvalidArgument&) {
        ++r.skipped;
      }
    }
    std::vector<PoseVec> e;
    for (int k = 0; k < filter.robots(); ++k) e.push_back(filter.pose(k));
    r.estimates.push_back(std::move(e));
  }
  r.us_per_update = r.applied > 0 ? us / r.applied : 0.0;
  return r;
}

DistributedRun runDistributed(const HallScenario& s, DistributedFleet& fleet) {
  DistributedRun r;
  double us = 0.0;
  for (std::size_t t = 0; t < s.steps.size(); ++t) {
    const HallStep& step = s.steps[t];
    if (t > 0)
      for (int k = 0; k < fleet.robots(); ++k) fleet.predict(k, step.odometry[static_cast<std::size_t>(k)]);
    for (const Measurement& m : step.measurements) {
      try {
        const auto t0 = Clock::now();
        fleet.update(m);
        us += usSince(t0);
        ++r.applied;
      } catch (const InvalidArgument&) {
        ++r.skipped;
      }
    }
    std::vector<PoseVec> e;
    for (int k = 0; k < fleet.robots(); ++k) e.push_back(fleet.robot(k).pose());
    r.estimates.push_back(std::move(e));
  }
  r.us_per_update_per_robot = r.applied > 0 ? us / r.applied / fleet.robots() : 0.0;
  return r;
}

double maxRelativeDifference(const Eigen::VectorXd& x, const Eigen::MatrixXd& L, const Eigen::VectorXd& x_ref,
                             const Eigen::MatrixXd& L_ref) {
  if (x.size() != x_ref.size() || L.rows() != L_ref.rows() || L.cols() != L_ref.cols())
    throw InvalidArgument("maxRelativeDifference: sizes differ");
  double worst = 0.0;
  for (Eigen::Index a = 0; a < x_ref.size(); ++a) {
    double d = x(a) - x_ref(a);
    if (a % 3 == 2) d = wrapAngle(d);
    worst = std::max(worst, std::abs(d) / std::max(std::abs(x_ref(a)), std::sqrt(L_ref(a, a))));
    for (Eigen::Index b = 0; b < x_ref.size(); ++b)
      worst = std::max(worst, std::abs(L(a, b) - L_ref(a, b)) / std::sqrt(L_ref(a, a) * L_ref(b, b)));
  }
  return worst;
}

}  // namespace selfloc::coop
