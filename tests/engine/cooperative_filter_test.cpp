// Cooperative localization (paper section 5): the measurement models' Jacobians against central
// differences, the distributed filter (eqs. 22-25) against the centralized one (eq. 21) after long random
// sequences of predictions and measurements of every kind, the paper's two-robot range example against a
// hand-written eq. 21, the factored prediction of the cross-correlations, the multi-robot update kernel at
// several thread counts, and bad input.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <optional>
#include <random>
#include <vector>

#include "engine/cooperative/centralized_filter.h"
#include "engine/cooperative/distributed_filter.h"
#include "engine/error.h"

namespace selfloc::coop {
namespace {

constexpr double kRadius = 0.3;
const Pose2 kLaserMount(0.15, 0.0, 0.0);

// The largest element-wise difference of state and covariance, each relative to the element's natural
// scale: |c_ab| bounded by sqrt(c_aa c_bb) (Cauchy-Schwarz) for the covariance, max(|c_a|, sqrt(c_aa)) for
// the state (angles compared wrapped).
double maxRelDiff(const Eigen::VectorXd& xd, const Eigen::MatrixXd& Ld, const Eigen::VectorXd& xc,
                  const Eigen::MatrixXd& Lc) {
  double worst = 0.0;
  for (Eigen::Index a = 0; a < xc.size(); ++a) {
    double d = xd(a) - xc(a);
    if (a % 3 == 2) d = wrapAngle(d);
    worst = std::max(worst, std::abs(d) / std::max(std::abs(xc(a)), std::sqrt(Lc(a, a))));
    for (Eigen::Index b = 0; b < xc.size(); ++b)
      worst = std::max(worst, std::abs(Ld(a, b) - Lc(a, b)) / std::sqrt(Lc(a, a) * Lc(b, b)));
  }
  return worst;
}

struct World {
  std::mt19937_64 rng;
  std::vector<PoseVec> truth;
  explicit World(int n, unsigned seed) : rng(seed) {
    std::uniform_real_distribution<double> px(0.0, 20.0), py(0.0, 12.0), pt(-3.1, 3.1);
    for (int k = 0; k < n; ++k) truth.emplace_back(px(rng), py(rng), pt(rng));
  }
  double gauss(double s) { return std::normal_distribution<double>(0.0, s)(rng); }
  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }
  int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng); }
};

Mat3 diag3(double a, double b, double c) { return Eigen::Vector3d(a, b, c).asDiagonal(); }

// A random measurement that is defined at both the truth and the estimates `est`, or none.
std::optional<Measurement> randomMeasurement(World& w, const std::vector<PoseVec>& est) {
  const int n = static_cast<int>(est.size());
  const int i = w.pick(n);
  int j = w.pick(n);
  const int kind = n == 1 ? 3 : w.pick(4);
  if (kind != 3 && j == i) j = (i + 1) % n;
  Measurement m;
  switch (kind) {
    case 0: {  // range along a ray aimed near robot j's estimated centre
      const Pose2 gi = toPose(est[static_cast<std::size_t>(i)]);
      const Vec2 o = gi.apply(kLaserMount.translation());
      const Vec2 c = est[static_cast<std::size_t>(j)].head<2>();
      const double dist = (c - o).norm();
      if (dist < 2 * kRadius) return std::nullopt;
      const double half = std::asin(kRadius / dist);
      const double dir = wrapAngle(std::atan2(c.y() - o.y(), c.x() - o.x()) - gi.theta + w.uniform(-0.5, 0.5) * half);
      m = rangeToBody(i, j, 0.0, 0.02, kLaserMount, dir, kRadius);
      break;
    }
    case 1: m = bearing(i, j, 0.0, 0.02); break;
    case 2: m = relativePose(i, j, Pose2(), diag3(0.01, 0.02, 0.003)); break;
    default: m = landmarkRangeBearing(i, Vec2(w.uniform(0, 20), w.uniform(0, 12)), 0.0, 0.0, 0.05, 0.03); break;
  }
  const PoseVec tj = m.robot_j == kNoRobot ? PoseVec::Zero() : w.truth[static_cast<std::size_t>(j)];
  const PoseVec ej = m.robot_j == kNoRobot ? PoseVec::Zero() : est[static_cast<std::size_t>(j)];
  try {
    (void)predictReading(m, est[static_cast<std::size_t>(i)], ej);
    MeasVec z = predictReading(m, w.truth[static_cast<std::size_t>(i)], tj);
    for (int r = 0; r < z.size(); ++r) z(r) += w.gauss(std::sqrt(m.noise(r, r)));
    m.z = z;
  } catch (const InvalidArgument&) {
    return std::nullopt;  // the ray misses at the truth or the estimate
  }
  return m;
}

Odometry randomOdometry(World& w) {
  Odometry u;
  u.increment = Pose2(w.uniform(0.0, 0.3), w.uniform(-0.05, 0.05), w.uniform(-0.3, 0.3));
  u.covariance = diag3(1e-4, 4e-5, 2e-4);
  return u;
}

std::vector<PoseVec> estimates(const CentralizedFilter& c) {
  std::vector<PoseVec> e;
  for (int k = 0; k < c.robots(); ++k) e.push_back(c.pose(k));
  return e;
}

// ---- measurement models ----

TEST(CoopMeasurements, JacobiansMatchCentralDifferences) {
  World w(2, 7);
  int checked = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const std::vector<PoseVec> est = {w.truth[0] + Eigen::Vector3d(w.gauss(0.1), w.gauss(0.1), w.gauss(0.05)),
                                      w.truth[1] + Eigen::Vector3d(w.gauss(0.1), w.gauss(0.1), w.gauss(0.05))};
    const auto m = randomMeasurement(w, est);
    if (!m) continue;
    const PoseVec xi = est[static_cast<std::size_t>(m->robot_i)];
    const PoseVec xj = m->robot_j == kNoRobot ? PoseVec::Zero() : est[static_cast<std::size_t>(m->robot_j)];
    const Linearization L = linearize(*m, xi, xj);
    const auto angular = angularComponents(m->kind);
    const double eps = 1e-6;
    for (int who = 0; who < 2; ++who) {
      for (int c = 0; c < 3; ++c) {
        PoseVec pi = xi, mi = xi, pj = xj, mj = xj;
        (who == 0 ? pi : pj)(c) += eps;
        (who == 0 ? mi : mj)(c) -= eps;
        const MeasVec d = predictReading(*m, pi, pj) - predictReading(*m, mi, mj);
        for (int r = 0; r < m->rows(); ++r) {
          const double num = (angular[static_cast<std::size_t>(r)] ? wrapAngle(d(r)) : d(r)) / (2 * eps);
          const double ana = who == 0 ? L.h_i(r, c) : L.h_j(r, c);
          EXPECT_NEAR(ana, num, 1e-6 * std::max(1.0, std::abs(num))) << kindName(m->kind) << " row " << r << " col " << c;
        }
      }
    }
    ++checked;
  }
  EXPECT_GT(checked, 200);
}

TEST(CoopMeasurements, RangeToBodyIsTheDistanceToTheCircle) {
  // Robot 0 at the origin facing +x, laser at the origin; robot 1's body (r = 0.3) centred 5 m ahead.
  const Measurement m = rangeToBody(0, 1, 0.0, 0.01, Pose2(), 0.0, 0.3);
  EXPECT_NEAR(predictReading(m, PoseVec(0, 0, 0), PoseVec(5, 0, 1.0))(0), 4.7, 1e-12);
  // A ray 0.2 m off the centre line meets the circle at x = 5 - sqrt(0.09 - 0.04).
  const Measurement off = rangeToBody(0, 1, 0.0, 0.01, Pose2(0.0, 0.2, 0.0), 0.0, 0.3);
  EXPECT_NEAR(predictReading(off, PoseVec(0, 0, 0), PoseVec(5, 0, 0))(0), 5 - std::sqrt(0.05), 1e-12);
  EXPECT_THROW(predictReading(m, PoseVec(0, 0, 0), PoseVec(5, 1, 0)), InvalidArgument);   // misses
  EXPECT_THROW(predictReading(m, PoseVec(0, 0, 0), PoseVec(-5, 0, 0)), InvalidArgument);  // behind
}

// ---- distributed == centralized ----

void runRandomSequence(int n, int events, unsigned seed) {
  World w(n, seed);
  std::vector<PoseVec> init;
  std::vector<Mat3> covs;
  for (int k = 0; k < n; ++k) {
    init.push_back(w.truth[static_cast<std::size_t>(k)] + Eigen::Vector3d(w.gauss(0.2), w.gauss(0.2), w.gauss(0.05)));
    covs.push_back(diag3(0.04 + 0.01 * k, 0.05, 0.0025));
  }
  CentralizedFilter central(init, covs);
  DistributedFilterOptions o;
  if (n == 10) {  // one fleet with the kernel split in chunks (the thread counts: CoopKernel below)
    o.grain = 3;
    o.threads = 2;
  }
  DistributedFleet fleet(init, covs, o);
  int updates = 0, predictions = 0;
  for (int e = 0; e < events; ++e) {
    if (w.uniform(0, 1) < 0.4) {
      const int k = w.pick(n);
      const Odometry u = randomOdometry(w);
      w.truth[static_cast<std::size_t>(k)] = toVec(toPose(w.truth[static_cast<std::size_t>(k)]) * u.increment);
      central.predict(k, u);
      fleet.predict(k, u);
      ++predictions;
    } else if (const auto m = randomMeasurement(w, estimates(central))) {
      central.update(*m);
      fleet.update(*m);
      ++updates;
    }
    if (e % 50 == 49 || e == events - 1) {
      const double d = maxRelDiff(fleet.jointState(), fleet.jointCovariance(), central.state(), central.covariance());
      ASSERT_LT(d, 1e-9) << "n=" << n << " after " << e + 1 << " events";
    }
  }
  EXPECT_GT(updates, events / 3);
  EXPECT_GT(predictions, events / 5);
  // The measurements did correlate the robots (else the comparison above would be trivial).
  double off = 0.0;
  for (int k = 1; k < n; ++k) off = std::max(off, central.block(0, k).cwiseAbs().maxCoeff());
  EXPECT_GT(off, 1e-6);
}

TEST(CoopDistributed, EqualsCentralizedAfterLongRandomSequences) {
  for (const int n : {2, 3, 5, 10, 50}) runRandomSequence(n, n >= 50 ? 400 : 600, 100u + static_cast<unsigned>(n));
}

TEST(CoopDistributed, PredictionMovesTheCrossCorrelationByF) {
  World w(3, 5);
  const std::vector<PoseVec> init = w.truth;
  const std::vector<Mat3> covs(3, diag3(0.04, 0.04, 0.01));
  CentralizedFilter central(init, covs);
  DistributedFleet fleet(init, covs);
  const Measurement m = relativePose(0, 1, relativePose(toPose(init[0]), toPose(init[1])), diag3(0.01, 0.01, 0.001));
  central.update(m);
  fleet.update(m);
  const Mat3 s01 = central.block(0, 1), s10 = central.block(1, 0), s11 = central.block(1, 1);
  ASSERT_GT(s01.cwiseAbs().maxCoeff(), 1e-4);
  const Odometry u{Pose2(0.5, 0.1, 0.4), diag3(1e-4, 1e-4, 1e-4)};
  const Mat3 F = moveByOdometry(central.pose(0), u).F;
  central.predict(0, u);
  fleet.predict(0, u);
  // Sigma_01' = F_0 Sigma_01; robot 1's blocks with anyone but robot 0 do not change.
  EXPECT_LT((central.block(0, 1) - F * s01).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((central.block(1, 0) - s10 * F.transpose()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(central.block(1, 1), s11);
  const Eigen::MatrixXd L = fleet.jointCovariance();
  EXPECT_LT((L.block<3, 3>(0, 3) - F * s01).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((L.block<3, 3>(3, 0) - s10 * F.transpose()).cwiseAbs().maxCoeff(), 1e-15);
  // Robot 1 stored nothing new: the factor of robot 0 carries the motion.
  EXPECT_EQ(fleet.robot(1).factor(), Mat3::Identity());
  EXPECT_LT((fleet.robot(0).factor() - F).cwiseAbs().maxCoeff(), 1e-15);
}

// ---- the paper's example (Figure 13): one laser range from robot 1 to robot 2's body ----

TEST(CoopPaper, OneRangeMeasurementUpdatesBothRobotsAsEq21Says) {
  const PoseVec x1(2.0, 3.0, 0.2), x2(7.0, 4.0, 2.0);
  const Mat3 P1 = diag3(0.01, 0.02, 0.001), P2 = diag3(0.09, 0.06, 0.01);
  // The ray aimed 0.1 m beside robot 2's estimated centre.
  const Vec2 o = toPose(x1).apply(kLaserMount.translation());
  const double dir = std::atan2(x2.y() - o.y(), x2.x() - o.x()) - x1.z() + 0.02;
  Measurement m = rangeToBody(0, 1, 0.0, 0.02, kLaserMount, dir, kRadius);
  m.z(0) = predictReading(m, x1, x2)(0) - 0.15;  // robot 2 is nearer than estimated
  CentralizedFilter central({x1, x2}, {P1, P2});
  DistributedFleet fleet({x1, x2}, {P1, P2});
  central.update(m);
  fleet.update(m);

  // Eq. 21 by hand on the 6-vector, with H by central differences (independent of linearize()).
  Eigen::Matrix<double, 6, 1> x;
  x << x1, x2;
  Eigen::Matrix<double, 6, 6> Lambda = Eigen::Matrix<double, 6, 6>::Zero();
  Lambda.topLeftCorner<3, 3>() = P1;
  Lambda.bottomRightCorner<3, 3>() = P2;
  Eigen::Matrix<double, 1, 6> H;
  for (int c = 0; c < 6; ++c) {
    Eigen::Matrix<double, 6, 1> p = x, q = x;
    p(c) += 1e-7;
    q(c) -= 1e-7;
    H(c) = (predictReading(m, p.head<3>(), p.tail<3>())(0) - predictReading(m, q.head<3>(), q.tail<3>())(0)) / 2e-7;
  }
  const double S = (H * Lambda * H.transpose())(0) + 0.02 * 0.02;
  const Eigen::Matrix<double, 6, 1> K = Lambda * H.transpose() / S;
  const Eigen::Matrix<double, 6, 1> xh = x + K * (m.z(0) - predictReading(m, x1, x2)(0));
  const Eigen::Matrix<double, 6, 6> Lh = Lambda - K * H * Lambda;

  for (int a = 0; a < 6; ++a) {
    EXPECT_NEAR(central.state()(a), xh(a), 1e-7);
    for (int b = 0; b < 6; ++b) EXPECT_NEAR(central.covariance()(a, b), Lh(a, b), 1e-9);
  }
  EXPECT_LT(maxRelDiff(fleet.jointState(), fleet.jointCovariance(), central.state(), central.covariance()), 1e-12);
  // Both estimates moved, toward each other (robot 2 is nearer), and the two are now correlated.
  EXPECT_GT((central.pose(0) - x1).head<2>().norm(), 1e-4);
  EXPECT_GT((central.pose(1) - x2).head<2>().norm(), 1e-3);
  EXPECT_LT((central.pose(1) - central.pose(0)).head<2>().norm(), (x2 - x1).head<2>().norm());
  EXPECT_GT(central.block(0, 1).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT(central.block(1, 1).trace(), P2.trace());
  // Robot 1 (index 0) holds its cross-correlation with robot 2 and it is eq. 21's.
  EXPECT_LT((fleet.robot(0).crossCovariance(1, fleet.robot(1).factor()) - central.block(0, 1)).cwiseAbs().maxCoeff(), 1e-15);
}

// ---- the multi-robot update kernel (P4) at several thread counts ----

TEST(CoopKernel, SameResultAtEveryThreadCountAndEqualToCentralized) {
  const int n = 120;
  std::vector<std::vector<double>> results;
  Eigen::MatrixXd central_row;
  for (const int threads : {1, 2, 3, 8}) {
    World w(n, 11);
    std::vector<PoseVec> init = w.truth;
    const std::vector<Mat3> covs(static_cast<std::size_t>(n), diag3(0.04, 0.04, 0.01));
    CentralizedFilter central(init, covs);
    DistributedFilterOptions o;
    o.threads = threads;
    o.grain = 16;
    DistributedFleet fleet(init, covs, o);
    for (int e = 0; e < 50; ++e) {
      if (const auto m = randomMeasurement(w, estimates(central))) {
        central.update(*m);
        fleet.update(*m);
      }
      const int k = w.pick(n);
      const Odometry u = randomOdometry(w);
      central.predict(k, u);
      fleet.predict(k, u);
    }
    EXPECT_EQ(fleet.robot(0).threads(), threads);
    std::vector<double> row;
    for (int l = 0; l < n; ++l) {
      const Mat3 s = fleet.robot(0).crossCovariance(l, fleet.robot(l).factor());
      row.insert(row.end(), s.data(), s.data() + 9);
    }
    results.push_back(row);
    const double d = maxRelDiff(fleet.jointState(), fleet.jointCovariance(), central.state(), central.covariance());
    EXPECT_LT(d, 1e-9) << threads << " threads";
  }
  for (std::size_t t = 1; t < results.size(); ++t) EXPECT_EQ(results[t], results[0]) << "thread count #" << t;
}

// ---- bad input ----

TEST(CoopBadInput, RejectedWithTheFiltersUnchanged) {
  World w(3, 3);
  const std::vector<Mat3> covs(3, diag3(0.04, 0.04, 0.01));
  CentralizedFilter central(w.truth, covs);
  DistributedFleet fleet(w.truth, covs);
  const Measurement good = relativePose(0, 1, relativePose(toPose(w.truth[0]), toPose(w.truth[1])), diag3(0.01, 0.01, 0.001));
  central.update(good);
  fleet.update(good);
  const Eigen::VectorXd x0 = central.state(), xd0 = fleet.jointState();
  const Eigen::MatrixXd L0 = central.covariance(), Ld0 = fleet.jointCovariance();

  auto expectRejected = [&](const Measurement& m, const std::string& words) {
    try {
      central.update(m);
      ADD_FAILURE() << "centralized accepted: " << words;
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
    EXPECT_THROW(fleet.update(m), InvalidArgument) << words;
  };
  Measurement unknown = good;
  unknown.robot_j = 3;
  expectRejected(unknown, "unknown observed robot 3");
  Measurement negative = good;
  negative.robot_i = -1;
  expectRejected(negative, "unknown measuring robot -1");
  Measurement indefinite = good;
  indefinite.noise(1, 1) = -0.01;
  expectRejected(indefinite, "not positive definite");
  Measurement singular = good;
  singular.noise.setZero();
  expectRejected(singular, "not positive definite");
  Measurement asym = good;
  asym.noise(0, 1) = 0.5;
  expectRejected(asym, "not symmetric");
  Measurement nan = good;
  nan.z(1) = std::nan("");
  expectRejected(nan, "non-finite");
  Measurement self = good;
  self.robot_j = 0;
  expectRejected(self, "cannot observe itself");
  Measurement miss = rangeToBody(0, 1, 3.0, 0.01, Pose2(), wrapAngle(std::atan2(w.truth[1].y() - w.truth[0].y(), w.truth[1].x() - w.truth[0].x()) - w.truth[0].z() + 1.5), 0.3);
  expectRejected(miss, "misses");

  Odometry bad{Pose2(0.1, 0, 0), diag3(1e-4, -1e-4, 1e-4)};
  EXPECT_THROW(central.predict(0, bad), InvalidArgument);
  EXPECT_THROW(fleet.predict(0, bad), InvalidArgument);
  Odometry nanu{Pose2(0.1, 0, 0), diag3(1e-4, 1e-4, 1e-4)};
  nanu.increment.x = std::nan("");
  EXPECT_THROW(central.predict(0, nanu), InvalidArgument);
  EXPECT_THROW(fleet.predict(0, nanu), InvalidArgument);
  try {
    central.predict(5, Odometry{});
    ADD_FAILURE();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown robot 5"), std::string::npos) << e.what();
  }
  EXPECT_THROW(fleet.predict(-2, Odometry{}), InvalidArgument);

  EXPECT_EQ(central.state(), x0);
  EXPECT_EQ(central.covariance(), L0);
  EXPECT_EQ(fleet.jointState(), xd0);
  EXPECT_EQ(fleet.jointCovariance(), Ld0);

  // The messages themselves: a corrupted broadcast or column leaves a robot unchanged.
  DistributedRobot r(2, 3, w.truth[2], covs[2]);
  const RobotState s1 = fleet.robot(1).state();
  BroadcastTerms b = fleet.robot(0).broadcast(good, &s1);
  std::vector<ColumnTerm> cols;
  for (int l = 0; l < 3; ++l) cols.push_back(fleet.robot(l).column(b));
  BroadcastTerms nanb = b;
  nanb.innovation(0) = std::nan("");
  EXPECT_THROW(r.update(nanb, cols), InvalidArgument);
  BroadcastTerms badS = b;
  badS.innovation_cov(0, 0) = -1;
  EXPECT_THROW(r.update(badS, cols), InvalidArgument);
  std::vector<ColumnTerm> short_cols(cols.begin(), cols.begin() + 2);
  EXPECT_THROW(r.update(b, short_cols), InvalidArgument);
  std::vector<ColumnTerm> swapped = cols;
  std::swap(swapped[0], swapped[1]);
  EXPECT_THROW(r.update(b, swapped), InvalidArgument);
  EXPECT_EQ(r.pose(), w.truth[2]);
  EXPECT_EQ(r.crossCovariance(0, Mat3::Identity()), Mat3::Zero());
  EXPECT_THROW(fleet.robot(1).broadcast(good, &s1), InvalidArgument);  // not robot 1's measurement
  EXPECT_THROW(DistributedRobot(3, 3, w.truth[0], covs[0]), InvalidArgument);
  EXPECT_THROW(CentralizedFilter({w.truth[0]}, {diag3(-1, 1, 1)}), InvalidArgument);
}

}  // namespace
}  // namespace selfloc::coop
