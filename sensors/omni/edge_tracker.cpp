#include "sensors/omni/edge_tracker.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>

#include "engine/error.h"

namespace selfloc::omni {

void EdgeTrackerOptions::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw InvalidArgument(std::string("EdgeTrackerOptions.") + name + " must be finite and > 0, got " +
                            std::to_string(v));
  };
  auto nonneg = [](double v, const char* name) {
    if (!(v >= 0.0) || !std::isfinite(v))
      throw InvalidArgument(std::string("EdgeTrackerOptions.") + name + " must be finite and >= 0, got " +
                            std::to_string(v));
  };
  positive(azimuth_sigma_rad, "azimuth_sigma_rad");
  nonneg(azimuth_process_sigma_rad, "azimuth_process_sigma_rad");
  nonneg(distance_sigma_rel, "distance_sigma_rel");
  positive(distance_sigma_floor_m, "distance_sigma_floor_m");
  nonneg(initial_inverse_distance_per_m, "initial_inverse_distance_per_m");
  positive(initial_inverse_distance_sigma_per_m, "initial_inverse_distance_sigma_per_m");
  positive(max_inverse_distance_per_m, "max_inverse_distance_per_m");
  positive(max_gate_rad, "max_gate_rad");
  nonneg(min_birth_separation_rad, "min_birth_separation_rad");
  if (!(gate_probability > 0.0 && gate_probability < 1.0))
    throw InvalidArgument("EdgeTrackerOptions.gate_probability must be in (0, 1), got " +
                          std::to_string(gate_probability));
  if (confirm_hits < 1) throw InvalidArgument("EdgeTrackerOptions.confirm_hits must be >= 1");
  if (tentative_max_misses < 1) throw InvalidArgument("EdgeTrackerOptions.tentative_max_misses must be >= 1");
  if (max_misses < 1) throw InvalidArgument("EdgeTrackerOptions.max_misses must be >= 1");
  if (common_rotation_min_tracks < 0) throw InvalidArgument("EdgeTrackerOptions.common_rotation_min_tracks must be >= 0");
  odometry.validate();
}

namespace {

// Inverse-distance measurement of a floor-contact distance D: 1/D with sigma_D / D^2.
std::pair<double, double> inverseDistance(double d, const EdgeTrackerOptions& o) {
  const double sd = o.distance_sigma_floor_m + o.distance_sigma_rel * d;
  return {1.0 / d, sd / (d * d)};
}

void clampInverseDistance(TrackState& s, const EdgeTrackerOptions& o) {
  s.x(1) = std::clamp(s.x(1), 0.0, o.max_inverse_distance_per_m);
}

}  // namespace

TrackState initTrack(const EdgeObservation& z, const EdgeTrackerOptions& o) {
  TrackState s;
  s.x(0) = wrapAngle(z.azimuth_rad);
  double rho = o.initial_inverse_distance_per_m, srho = o.initial_inverse_distance_sigma_per_m;
  if (z.distance_m && *z.distance_m > 0.0 && std::isfinite(*z.distance_m))
    std::tie(rho, srho) = inverseDistance(*z.distance_m, o);
  s.x(1) = rho;
  s.P = Eigen::Vector2d(o.azimuth_sigma_rad * o.azimuth_sigma_rad, srho * srho).asDiagonal();
  clampInverseDistance(s, o);
  return s;
}

TrackState predictTrack(const TrackState& s, const Pose2& u, const Eigen::Matrix3d& Q, const EdgeTrackerOptions& o) {
  const double phi = s.x(0), rho = s.x(1);
  const double c = std::cos(u.theta), sn = std::sin(u.theta);
  Eigen::Matrix2d Rm;  // R(-dtheta): old-frame vectors into the new frame
  Rm << c, sn, -sn, c;
  Eigen::Matrix2d dRm;  // d R(-dtheta) / d dtheta
  dRm << -sn, c, -c, -sn;
  const Eigen::Vector2d e(std::cos(phi), std::sin(phi));
  const Eigen::Vector2d t(u.x, u.y);
  // The edge at e / rho in the old frame is at q / rho in the new one (eqs. 13-15 with rotation).
  const Eigen::Vector2d q = Rm * (e - rho * t);
  const double qn2 = q.squaredNorm(), qn = std::sqrt(qn2);
  TrackState out = s;
  if (qn < 1e-9) {  // the robot drove through the edge: nothing to predict, forget the distance
    out.P(1, 1) += o.initial_inverse_distance_sigma_per_m * o.initial_inverse_distance_sigma_per_m;
    return out;
  }
  out.x(0) = std::atan2(q.y(), q.x());  // eq. 17
  out.x(1) = rho / qn;
  const Eigen::Vector2d dphi_dq(-q.y() / qn2, q.x() / qn2);  // gradients, as columns
  const Eigen::Vector2d drho_dq = -rho * q / (qn2 * qn);
  const Eigen::Vector2d dq_dphi = Rm * Eigen::Vector2d(-e.y(), e.x());
  const Eigen::Vector2d dq_drho = -Rm * t;
  Eigen::Matrix<double, 2, 3> dq_du;
  dq_du.leftCols<2>() = -rho * Rm;
  dq_du.col(2) = dRm * (e - rho * t);
  Eigen::Matrix2d F;
  F << dphi_dq.dot(dq_dphi), dphi_dq.dot(dq_drho), drho_dq.dot(dq_dphi), 1.0 / qn + drho_dq.dot(dq_drho);
  Eigen::Matrix<double, 2, 3> G;
  G.row(0) = dphi_dq.transpose() * dq_du;
  G.row(1) = drho_dq.transpose() * dq_du;
  out.P = F * s.P * F.transpose() + G * Q * G.transpose();
  out.P(0, 0) += o.azimuth_process_sigma_rad * o.azimuth_process_sigma_rad;
  out.P = 0.5 * (out.P + out.P.transpose());
  clampInverseDistance(out, o);
  return out;
}

TrackInnovation trackInnovation(const TrackState& s, const EdgeObservation& z, const EdgeTrackerOptions& o) {
  const bool with_d = z.distance_m && *z.distance_m > 0.0 && std::isfinite(*z.distance_m);
  const int n = with_d ? 2 : 1;
  TrackInnovation in;
  in.nu.resize(n);
  in.R = TrackInnovation::Mat::Zero(n, n);
  in.nu(0) = wrapAngle(z.azimuth_rad - s.x(0));
  in.R(0, 0) = o.azimuth_sigma_rad * o.azimuth_sigma_rad;
  if (with_d) {
    const auto [rho, srho] = inverseDistance(*z.distance_m, o);
    in.nu(1) = rho - s.x(1);
    in.R(1, 1) = srho * srho;
  }
  in.S = s.P.topLeftCorner(n, n) + in.R;  // H selects the first n states
  in.mahalanobis2 = in.nu.dot(in.S.ldlt().solve(in.nu));
  in.azimuth_mahalanobis2 = in.nu(0) * in.nu(0) / in.S(0, 0);
  return in;
}

TrackState updateTrack(const TrackState& s, const TrackInnovation& in, const EdgeTrackerOptions& o) {
  const int n = in.dof();
  const Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, 2> PHt = s.P.leftCols(n);
  const Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, 2> K = in.S.ldlt().solve(PHt.transpose()).transpose();
  TrackState out;
  out.x = s.x + K * in.nu;
  out.x(0) = wrapAngle(out.x(0));
  Eigen::Matrix<double, Eigen::Dynamic, 2, 0, 2, 2> H = Eigen::Matrix<double, Eigen::Dynamic, 2, 0, 2, 2>::Zero(n, 2);
  for (int i = 0; i < n; ++i) H(i, i) = 1.0;
  const Eigen::Matrix2d IKH = Eigen::Matrix2d::Identity() - K * H;
  out.P = IKH * s.P * IKH.transpose() + K * in.R * K.transpose();
  out.P = 0.5 * (out.P + out.P.transpose());
  clampInverseDistance(out, o);
  return out;
}

EdgeTracker::EdgeTracker(EdgeTrackerOptions options) : o_(std::move(options)) { o_.validate(); }

void EdgeTracker::step(std::size_t frame, double t, const Pose2& odometry,
                       const std::vector<EdgeObservation>& detections) {
  // Predict through the odometry increment since the last frame.
  last_increment_ = last_odometry_ ? relativePose(*last_odometry_, odometry) : Pose2();
  last_odometry_ = odometry;
  const Eigen::Matrix3d Q = incrementCovariance(last_increment_, o_.odometry);
  for (auto& tr : tracks_) {
    tr.state = predictTrack(tr.state, last_increment_, Q, o_);
    tr.detection = -1;
  }

  // Section 3.3: "correct the estimate ... by considering also the information coming from the other
  // tracked edges". An odometry heading error turns every edge alike, so the median offset between the
  // confirmed tracks and their nearest detections corrects all the predictions before association
  // (otherwise a row of evenly spaced edges can shift by one track).
  if (o_.common_rotation_min_tracks > 0) {
    std::vector<double> offsets;
    for (const auto& tr : tracks_) {
      if (!tr.confirmed) continue;
      double best = o_.max_gate_rad;
      bool found = false;
      for (const auto& z : detections) {
        if (!std::isfinite(z.azimuth_rad)) continue;
        const double d = wrapAngle(z.azimuth_rad - tr.azimuth());
        if (std::abs(d) < std::abs(best)) {
          best = d;
          found = true;
        }
      }
      if (found && best * best <= chiSquareGate(1, o_.gate_probability) * (tr.state.P(0, 0) + o_.azimuth_sigma_rad * o_.azimuth_sigma_rad))
        offsets.push_back(best);
    }
    if (static_cast<int>(offsets.size()) >= o_.common_rotation_min_tracks) {
      std::nth_element(offsets.begin(), offsets.begin() + offsets.size() / 2, offsets.end());
      const double off = offsets[offsets.size() / 2];
      for (auto& tr : tracks_) tr.state.x(0) = wrapAngle(tr.state.x(0) + off);
      last_rotation_correction_ = off;
    } else {
      last_rotation_correction_ = 0.0;
    }
  }

  // Gate every (track, detection) pair; keep the innovations so the update need not recompute them.
  const double gate1 = chiSquareGate(1, o_.gate_probability), gate2 = chiSquareGate(2, o_.gate_probability);
  struct Pair {
    bool tentative;
    double cost;
    std::size_t track, det;
    TrackInnovation in;
  };
  std::vector<Pair> pairs;
  for (std::size_t i = 0; i < tracks_.size(); ++i)
    for (std::size_t j = 0; j < detections.size(); ++j) {
      if (!std::isfinite(detections[j].azimuth_rad)) continue;  // a broken detection is no detection
      TrackInnovation in = trackInnovation(tracks_[i].state, detections[j], o_);
      if (std::abs(in.nu(0)) > o_.max_gate_rad) continue;
      if (in.mahalanobis2 > (in.dof() == 2 ? gate2 : gate1)) continue;
      pairs.push_back({!tracks_[i].confirmed, in.azimuth_mahalanobis2, i, j, std::move(in)});
    }
  // Confirmed tracks choose first, then nearest first; ties by index so the result is deterministic.
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    return std::tie(a.tentative, a.cost, a.track, a.det) < std::tie(b.tentative, b.cost, b.track, b.det);
  });
  assignment_.assign(detections.size(), -1);
  std::vector<char> det_used(detections.size(), 0);
  for (const Pair& p : pairs) {
    EdgeTrack& tr = tracks_[p.track];
    if (tr.detection >= 0 || det_used[p.det]) continue;
    det_used[p.det] = 1;
    tr.detection = static_cast<int>(p.det);
    tr.state = updateTrack(tr.state, p.in, o_);
    ++tr.hits;
    tr.misses = 0;
    tr.last_frame = frame;
    if (tr.hits >= o_.confirm_hits) tr.confirmed = true;
    tr.history.push_back({frame, t, odometry, detections[p.det].azimuth_rad, detections[p.det].distance_m});
    assignment_[p.det] = tr.id;
  }

  // Misses and deaths.
  std::vector<EdgeTrack> alive;
  alive.reserve(tracks_.size() + detections.size());
  for (auto& tr : tracks_) {
    if (tr.detection < 0) ++tr.misses;
    const bool dead = tr.confirmed ? tr.misses >= o_.max_misses : tr.misses >= o_.tentative_max_misses;
    if (!dead)
      alive.push_back(std::move(tr));
    else if (o_.keep_finished && tr.confirmed)
      finished_.push_back(std::move(tr));
  }
  tracks_ = std::move(alive);

  // Births from the detections no track took, unless right on top of a track's prediction (a second
  // response of the same edge).
  const std::size_t n_old = tracks_.size();
  for (std::size_t j = 0; j < detections.size(); ++j) {
    if (det_used[j] || !std::isfinite(detections[j].azimuth_rad)) continue;
    bool near = false;
    for (std::size_t i = 0; i < n_old && !near; ++i)
      near = std::abs(wrapAngle(detections[j].azimuth_rad - tracks_[i].azimuth())) < o_.min_birth_separation_rad;
    if (near) continue;
    EdgeTrack tr;
    tr.id = next_id_++;
    tr.state = initTrack(detections[j], o_);
    tr.hits = 1;
    tr.confirmed = o_.confirm_hits <= 1;
    tr.born_frame = tr.last_frame = frame;
    tr.detection = static_cast<int>(j);
    tr.history.push_back({frame, t, odometry, detections[j].azimuth_rad, detections[j].distance_m});
    assignment_[j] = tr.id;
    tracks_.push_back(std::move(tr));
  }
}

}  // namespace selfloc::omni
