#include "engine/cooperative/distributed_filter.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>

#include "engine/error.h"

namespace selfloc::coop {

void DistributedFilterOptions::validate() const {
  if (threads < 0) throw InvalidArgument("cooperative threads must be >= 0 (0: all cores), got " + std::to_string(threads));
  if (grain == 0) throw InvalidArgument("cooperative grain must be >= 1");
}

namespace {

// An m x 3 block as a 3 x 3 one with zero rows below m, so every kernel product is a fixed 3x3 one.
Mat3 pad(const MeasJac& h) {
  Mat3 p = Mat3::Zero();
  p.topRows(h.rows()) = h;
  return p;
}

// S^-1 padded with zeros.
Mat3 paddedInverse(const MeasMat& S) {
  Mat3 p = Mat3::Zero();
  const Eigen::LLT<MeasMat> llt(S);
  p.topLeftCorner(S.rows(), S.cols()) = llt.solve(MeasMat::Identity(S.rows(), S.cols()));
  return p;
}

Eigen::Vector3d paddedVector(const MeasVec& v) {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  p.head(v.size()) = v;
  return p;
}

void checkRobot(int k, int robots, const std::string& what) {
  if (k < 0 || k >= robots)
    throw InvalidArgument(what + ": unknown robot " + std::to_string(k) + " (robots are 0.." +
                          std::to_string(robots - 1) + ")");
}

}  // namespace

void BroadcastTerms::validate(int robots) const {
  // The cheap checks first; messages are only built for a failure (this runs on every robot for every
  // measurement).
  auto fail = [&](const std::string& why) {
    throw InvalidArgument("broadcast terms of robot " + std::to_string(robot_i) + ": " + why);
  };
  if (robot_i < 0 || robot_i >= robots)
    fail("unknown robot " + std::to_string(robot_i) + " (robots are 0.." + std::to_string(robots - 1) + ")");
  if (robot_j != kNoRobot) {
    if (robot_j < 0 || robot_j >= robots)
      fail("unknown robot " + std::to_string(robot_j) + " (robots are 0.." + std::to_string(robots - 1) + ")");
    if (robot_j == robot_i) fail("a robot cannot observe itself");
  }
  if (rows < 1 || rows > kMaxRows) fail("a reading of " + std::to_string(rows) + " values");
  if (h_i.rows() != rows || h_j.rows() != rows || innovation.size() != rows || innovation_cov.rows() != rows ||
      innovation_cov.cols() != rows)
    fail("term sizes do not match the reading's " + std::to_string(rows) + " values");
  if (!h_i.allFinite() || !h_j.allFinite() || !x_i.allFinite() || !x_j.allFinite() || !innovation.allFinite() ||
      !phi_i.allFinite() || !phi_j.allFinite() || !innovation_cov.allFinite())
    fail("a non-finite value (NaN or infinity)");
  const double scale = std::max(1.0, innovation_cov.cwiseAbs().maxCoeff());
  if ((innovation_cov - innovation_cov.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale)
    fail("the innovation covariance is not symmetric");
  if (Eigen::LLT<MeasMat>(innovation_cov).info() != Eigen::Success)
    fail("the innovation covariance is not positive definite");
  if (!(std::abs(phi_i.determinant()) > 1e-12) || !(std::abs(phi_j.determinant()) > 1e-12)) fail("a singular factor Phi");
}

RobotState updatedState(const RobotState& s, const BroadcastTerms& b, const ColumnTerm& c) {
  const Mat3 Sinv = paddedInverse(b.innovation_cov);
  const Mat3 u = c.v * s.phi.transpose();  // u_l = h_i Sigma_il + h_j Sigma_jl
  const Mat3 gain = u.transpose() * Sinv;  // Sigma_l. H^T S^-1: robot l's rows of the Kalman gain
  RobotState r = s;
  r.pose += gain * paddedVector(b.innovation);  // eq. 23
  r.pose.z() = wrapAngle(r.pose.z());
  r.covariance -= gain * u;  // eq. 24
  return r;
}

DistributedRobot::DistributedRobot(int id, int robots, const PoseVec& pose, const Mat3& covariance,
                                   const DistributedFilterOptions& options)
    : id_(id), options_(options), pose_(pose), covariance_(covariance) {
  options_.validate();
  if (robots < 1) throw InvalidArgument("distributed filter: at least one robot");
  checkRobot(id, robots, "distributed filter");
  requireFinite(pose, "distributed filter: initial pose of robot " + std::to_string(id));
  requireCovariance(covariance, false, "distributed filter: initial covariance of robot " + std::to_string(id));
  pose_.z() = wrapAngle(pose_.z());
  sigma_.assign(static_cast<std::size_t>(robots), Mat3::Zero());
  arena_ = options_.threads > 0 ? std::make_unique<tbb::task_arena>(options_.threads)
                                : std::make_unique<tbb::task_arena>();
}

DistributedRobot::~DistributedRobot() = default;
DistributedRobot::DistributedRobot(DistributedRobot&&) noexcept = default;
DistributedRobot& DistributedRobot::operator=(DistributedRobot&&) noexcept = default;

int DistributedRobot::threads() const { return arena_->max_concurrency(); }

Mat3 DistributedRobot::crossCovariance(int l, const Mat3& phi_l) const {
  checkRobot(l, robots(), "cross-covariance of robot " + std::to_string(id_));
  if (l == id_) return covariance_;
  return phi_ * sigma_[static_cast<std::size_t>(l)] * phi_l.transpose();
}

std::size_t DistributedRobot::bytes() const {
  return sizeof(*this) + sigma_.capacity() * sizeof(Mat3);
}

void DistributedRobot::predict(const Odometry& u) {
  u.validate();
  const MotionStep step = moveByOdometry(pose_, u);
  pose_ = step.pose;
  covariance_ = step.F * covariance_ * step.F.transpose() + step.process_noise;
  phi_ = step.F * phi_;  // Sigma_kl' = F_k Sigma_kl for every l, kept in the factor
}

BroadcastTerms DistributedRobot::broadcast(const Measurement& m, const RobotState* observed) const {
  m.validate(robots());
  if (m.robot_i != id_)
    throw InvalidArgument(m.describe() + ": robot " + std::to_string(id_) + " can only broadcast its own measurements");
  const int j = m.robot_j;
  RobotState other;
  if (j != kNoRobot) {
    if (!observed) throw InvalidArgument(m.describe() + ": robot " + std::to_string(j) + "'s state is missing");
    if (observed->robot != j)
      throw InvalidArgument(m.describe() + ": the state given is robot " + std::to_string(observed->robot) + "'s");
    requireFinite(observed->pose, m.describe() + ": robot " + std::to_string(j) + "'s pose");
    requireFinite(observed->covariance, m.describe() + ": robot " + std::to_string(j) + "'s covariance");
    requireFinite(observed->phi, m.describe() + ": robot " + std::to_string(j) + "'s factor");
    other = *observed;
  }
  const Linearization L = linearize(m, pose_, other.pose);
  BroadcastTerms b;
  b.robot_i = id_;
  b.robot_j = j;
  b.rows = m.rows();
  b.h_i = L.h_i;
  b.h_j = L.h_j;
  b.x_i = pose_;
  b.x_j = other.pose;
  b.innovation = L.innovation;
  b.phi_i = phi_;
  b.phi_j = j == kNoRobot ? Mat3::Identity() : other.phi;
  // Eq. 22 for an m-vector reading.
  Eigen::MatrixXd S = L.h_i * covariance_ * L.h_i.transpose() + m.noise;
  if (j != kNoRobot) {
    const Mat3 sigma_ij = phi_ * sigma_[static_cast<std::size_t>(j)] * other.phi.transpose();
    const Eigen::MatrixXd cross = L.h_i * sigma_ij * L.h_j.transpose();
    S += cross + cross.transpose() + L.h_j * other.covariance * L.h_j.transpose();
  }
  b.innovation_cov = 0.5 * (S + S.transpose());
  if (Eigen::LLT<Eigen::MatrixXd>(b.innovation_cov).info() != Eigen::Success || !b.innovation_cov.allFinite())
    throw InvalidArgument(m.describe() + ": the innovation covariance is not positive definite");
  return b;
}

ColumnTerm DistributedRobot::column(const BroadcastTerms& b) const {
  b.validate(robots());
  const Mat3 hi = pad(b.h_i), hj = pad(b.h_j);
  const Mat3 ai = hi * b.phi_i, aj = hj * b.phi_j;
  const bool has_j = b.robot_j != kNoRobot;
  ColumnTerm c;
  c.robot = id_;
  if (id_ == b.robot_i) {
    // u_i = h_i Sigma_ii + h_j Sigma_ji; v_i = u_i Phi_i^-T = h_i Sigma_ii Phi_i^-T + a_j sigma_ij^T.
    c.v = hi * covariance_ * phi_.inverse().transpose();
    if (has_j) c.v += aj * sigma_[static_cast<std::size_t>(b.robot_j)].transpose();
  } else if (has_j && id_ == b.robot_j) {
    c.v = ai * sigma_[static_cast<std::size_t>(b.robot_i)].transpose() + hj * covariance_ * phi_.inverse().transpose();
  } else {
    c.v = ai * sigma_[static_cast<std::size_t>(b.robot_i)].transpose();
    if (has_j) c.v += aj * sigma_[static_cast<std::size_t>(b.robot_j)].transpose();
  }
  return c;
}

void DistributedRobot::checkUpdate(const BroadcastTerms& b, std::span<const ColumnTerm> columns) const {
  b.validate(robots());
  const std::string what = "update of robot " + std::to_string(id_);
  if (columns.size() != sigma_.size())
    throw InvalidArgument(what + ": " + std::to_string(columns.size()) + " columns for " + std::to_string(sigma_.size()) + " robots");
  for (std::size_t l = 0; l < columns.size(); ++l) {
    if (columns[l].robot != static_cast<int>(l))
      throw InvalidArgument(what + ": column " + std::to_string(l) + " is robot " + std::to_string(columns[l].robot) + "'s");
    if (!columns[l].v.allFinite())
      throw InvalidArgument(what + ": robot " + std::to_string(l) + "'s column has a non-finite value");
  }
}

void DistributedRobot::update(const BroadcastTerms& b, std::span<const ColumnTerm> columns) {
  checkUpdate(b, columns);
  const RobotState s = updatedState(state(), b, columns[static_cast<std::size_t>(id_)]);
  // Eq. 25 factored: sigma_kl -= v_k^T S^-1 v_l for every l != k, each block on its own (no reduction),
  // so the result is the same at every thread count.
  const Mat3 w = columns[static_cast<std::size_t>(id_)].v.transpose() * paddedInverse(b.innovation_cov);
  const std::size_t n = sigma_.size(), self = static_cast<std::size_t>(id_);
  Mat3* sigma = sigma_.data();
  const ColumnTerm* col = columns.data();
  auto range = [&](std::size_t lo, std::size_t hi) {
    for (std::size_t l = lo; l < hi; ++l)
      if (l != self) sigma[l].noalias() -= w * col[l].v;
  };
  if (n <= options_.grain) {
    range(0, n);
  } else {
    arena_->execute([&] {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, options_.grain),
                        [&](const tbb::blocked_range<std::size_t>& r) { range(r.begin(), r.end()); });
    });
  }
  pose_ = s.pose;
  covariance_ = s.covariance;
}

DistributedFleet::DistributedFleet(const std::vector<PoseVec>& poses, const std::vector<Mat3>& covariances,
                                   const DistributedFilterOptions& options) {
  if (poses.empty()) throw InvalidArgument("distributed fleet: at least one robot");
  if (covariances.size() != poses.size())
    throw InvalidArgument("distributed fleet: " + std::to_string(poses.size()) + " poses but " +
                          std::to_string(covariances.size()) + " covariances");
  const int n = static_cast<int>(poses.size());
  robots_.reserve(poses.size());
  for (int k = 0; k < n; ++k) robots_.emplace_back(k, n, poses[k], covariances[k], options);
  columns_.resize(poses.size());
}

const DistributedRobot& DistributedFleet::robot(int k) const {
  checkRobot(k, robots(), "distributed fleet");
  return robots_[static_cast<std::size_t>(k)];
}

void DistributedFleet::predict(int robot, const Odometry& u) {
  checkRobot(robot, robots(), "distributed fleet: prediction");
  robots_[static_cast<std::size_t>(robot)].predict(u);
}

void DistributedFleet::update(const Measurement& m) {
  m.validate(robots());
  const RobotState observed = m.robot_j == kNoRobot ? RobotState{} : robot(m.robot_j).state();
  const BroadcastTerms b = robots_[static_cast<std::size_t>(m.robot_i)].broadcast(m, &observed);
  for (std::size_t l = 0; l < robots_.size(); ++l) columns_[l] = robots_[l].column(b);
  robots_.front().checkUpdate(b, columns_);  // the same check passes for all, so none fails half-way
  for (auto& r : robots_) r.update(b, columns_);
}

Eigen::VectorXd DistributedFleet::jointState() const {
  Eigen::VectorXd x(3 * robots());
  for (int k = 0; k < robots(); ++k) x.segment<3>(3 * k) = robots_[static_cast<std::size_t>(k)].pose();
  return x;
}

Eigen::MatrixXd DistributedFleet::jointCovariance() const {
  const int n = robots();
  Eigen::MatrixXd L(3 * n, 3 * n);
  for (int k = 0; k < n; ++k)
    for (int l = 0; l < n; ++l)
      L.block<3, 3>(3 * k, 3 * l) = robots_[static_cast<std::size_t>(k)].crossCovariance(l, robots_[static_cast<std::size_t>(l)].factor());
  return L;
}

}  // namespace selfloc::coop
