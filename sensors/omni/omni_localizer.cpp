#include "sensors/omni/omni_localizer.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <tuple>

#include "engine/error.h"

namespace selfloc::omni {

void OmniRecoveryOptions::validate() const {
  relocalization.validate();
  if (min_ranged_tracks < 1) throw InvalidArgument("OmniRecoveryOptions.min_ranged_tracks must be >= 1");
  if (!(min_consistent_share > 0.0 && min_consistent_share <= 1.0))
    throw InvalidArgument("OmniRecoveryOptions.min_consistent_share must lie in (0, 1]");
  if (lost_frames < 1) throw InvalidArgument("OmniRecoveryOptions.lost_frames must be >= 1");
  if (confirm_frames < 1) throw InvalidArgument("OmniRecoveryOptions.confirm_frames must be >= 1");
  for (const auto& [v, name] : {std::pair{agree_position_m, "agree_position_m"}, {agree_heading_rad, "agree_heading_rad"},
                                {restart_sigma_xy_m, "restart_sigma_xy_m"}, {restart_sigma_theta_rad, "restart_sigma_theta_rad"}})
    if (!(v > 0.0) || !std::isfinite(v))
      throw InvalidArgument(std::string("OmniRecoveryOptions.") + name + " must be finite and > 0, got " + std::to_string(v));
}

void OmniLocalizerOptions::validate() const {
  recovery.validate();
  tracker.validate();
  odometry.validate();
  triangulation.validate();
  selection.validate();
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw InvalidArgument(std::string("OmniLocalizerOptions.") + name + " must be finite and > 0, got " +
                            std::to_string(v));
  };
  auto nonneg = [](double v, const char* name) {
    if (!(v >= 0.0) || !std::isfinite(v))
      throw InvalidArgument(std::string("OmniLocalizerOptions.") + name + " must be finite and >= 0, got " +
                            std::to_string(v));
  };
  positive(initial_sigma_xy_m, "initial_sigma_xy_m");
  positive(initial_sigma_theta_rad, "initial_sigma_theta_rad");
  positive(bearing_sigma_rad, "bearing_sigma_rad");
  positive(distance_sigma_floor_m, "distance_sigma_floor_m");
  nonneg(distance_sigma_rel, "distance_sigma_rel");
  nonneg(distance_sigma_quad_per_m, "distance_sigma_quad_per_m");
  nonneg(min_landmark_range_m, "min_landmark_range_m");
  positive(max_landmark_range_m, "max_landmark_range_m");
  nonneg(ambiguity_margin, "ambiguity_margin");
  positive(triangulated_range_max_rel_sigma, "triangulated_range_max_rel_sigma");
  if (!(gate_probability > 0.0 && gate_probability < 1.0))
    throw InvalidArgument("OmniLocalizerOptions.gate_probability must be in (0, 1)");
  if (min_track_hits < 1) throw InvalidArgument("OmniLocalizerOptions.min_track_hits must be >= 1");
  if (label_max_failures < 1) throw InvalidArgument("OmniLocalizerOptions.label_max_failures must be >= 1");
  if (triangulation_views < 2) throw InvalidArgument("OmniLocalizerOptions.triangulation_views must be >= 2");
}

OmniLocalizer::OmniLocalizer(std::vector<Vec2> landmarks, const Pose2& initial_pose, OmniLocalizerOptions options)
    : o_(std::move(options)), landmarks_(std::move(landmarks)), initial_pose_(initial_pose), tracker_(o_.tracker) {
  o_.validate();
  if (landmarks_.empty()) throw InvalidArgument("OmniLocalizer: the map has no landmarks");
  for (const Vec2& l : landmarks_)
    if (!l.allFinite()) throw InvalidArgument("OmniLocalizer: a landmark is not finite");
  const double sxy = o_.initial_sigma_xy_m, st = o_.initial_sigma_theta_rad;
  ekf_ = PoseEkfState::at(initial_pose_, Eigen::Vector3d(sxy * sxy, sxy * sxy, st * st).asDiagonal());
}

int OmniLocalizer::landmarkOf(int track_id) const {
  const auto it = labels_.find(track_id);
  return it == labels_.end() ? -1 : it->second.landmark;
}

namespace {

// The distance of a track's edge from the robot now, triangulated over up to `n` views spread along the
// track's history (eqs. 13-20 by least squares), with its standard deviation.
std::optional<std::pair<double, double>> triangulatedRange(const EdgeTrack& tr, const Pose2& odometry_now,
                                                           const OmniLocalizerOptions& o) {
  const auto& h = tr.history;
  if (h.size() < 2) return std::nullopt;
  const std::size_t n = std::min<std::size_t>(h.size(), static_cast<std::size_t>(o.triangulation_views));
  std::vector<BearingView> views;
  views.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = n == 1 ? 0 : k * (h.size() - 1) / (n - 1);
    views.push_back({h[i].odometry, h[i].azimuth_rad});
  }
  const auto tri = triangulate(views, o.triangulation);
  if (!tri) return std::nullopt;
  const Vec2 p = odometry_now.inverse().apply(tri->point);
  const double r = p.norm();
  if (r < 1e-6) return std::nullopt;
  const Vec2 u_odo = odometry_now.rotate(p / r);  // the ray's direction in the odometry frame
  const double sigma = std::sqrt(std::max(0.0, u_odo.dot(tri->cov * u_odo)));
  if (sigma > o.triangulated_range_max_rel_sigma * r) return std::nullopt;
  return std::make_pair(r, sigma);
}

}  // namespace

OmniFrameResult OmniLocalizer::step(double t, const Pose2& odometry, const std::vector<EdgeObservation>& edges) {
  // Prediction through the odometry increment (the first frame is the initial pose itself).
  Pose2 increment;
  if (last_odometry_) {
    increment = relativePose(*last_odometry_, odometry);
    ekf_ = predictPose(ekf_, increment, incrementCovariance(increment, o_.odometry));
  }
  last_odometry_ = odometry;
  tracker_.step(frame_, t, odometry, edges);
  ++frame_;

  // Labels of dead tracks go with them.
  std::vector<int> alive_ids;
  for (const auto& tr : tracker_.tracks()) alive_ids.push_back(tr.id);
  std::erase_if(labels_, [&](const auto& kv) {
    return std::find(alive_ids.begin(), alive_ids.end(), kv.first) == alive_ids.end();
  });

  const double gate1 = chiSquareGate(1, o_.gate_probability), gate2 = chiSquareGate(2, o_.gate_probability);
  auto gateOf = [&](const PointInnovation& in) { return in.dof() == 2 ? gate2 : gate1; };
  const double pos_sigma = std::sqrt(std::max(0.0, ekf_.cov(0, 0) + ekf_.cov(1, 1)));
  const double max_range = o_.max_landmark_range_m + 3.0 * pos_sigma;

  struct Candidate {
    bool labelled;
    double d2;
    std::size_t track;  // index into tracker_.tracks()
    int landmark;
    PointMeasurement update;  // what corrects the pose: bearing, and a measured distance if any
  };
  std::vector<Candidate> cand;
  OmniFrameResult res;
  const auto& tracks = tracker_.tracks();
  for (std::size_t k = 0; k < tracks.size(); ++k) {
    const EdgeTrack& tr = tracks[k];
    if (tr.detection < 0 || tr.hits < o_.min_track_hits) continue;
    const EdgeObservation& z = edges[static_cast<std::size_t>(tr.detection)];
    PointMeasurement upd;
    upd.bearing_rad = z.azimuth_rad;
    upd.bearing_sigma_rad = o_.bearing_sigma_rad;
    if (o_.use_distance && z.distance_m && *z.distance_m > 0.0 && std::isfinite(*z.distance_m)) {
      const double d = *z.distance_m;
      upd.range_m = d;
      upd.range_sigma_m = o_.distance_sigma_floor_m + o_.distance_sigma_rel * d + o_.distance_sigma_quad_per_m * d * d;
    }
    // Association also uses a triangulated distance when no distance was measured.
    PointMeasurement assoc = upd;
    if (!assoc.range_m)
      if (const auto tri = triangulatedRange(tr, odometry, o_)) {
        assoc.range_m = tri->first;
        assoc.range_sigma_m = std::hypot(tri->second, o_.distance_sigma_floor_m);
      }

    // The filter's consistency (recovery): does a track with a distance fit some map edge in the gate?
    const bool ranged = assoc.range_m.has_value();
    if (ranged) ++res.ranged;
    // Search the map: the best gated edge and the runner-up, in gate-relative Mahalanobis^2.
    double best = std::numeric_limits<double>::infinity(), second = best;
    int best_l = -1;
    for (std::size_t l = 0; l < landmarks_.size(); ++l) {
      const double r = (landmarks_[l] - ekf_.mean.head<2>()).norm();
      if (r < o_.min_landmark_range_m || r > max_range) continue;
      const PointInnovation in = pointInnovation(ekf_, landmarks_[l], assoc);
      const double d2 = in.mahalanobis2 - gateOf(in);  // comparable across 1 and 2 rows
      if (d2 < best) {
        second = best;
        best = d2;
        best_l = static_cast<int>(l);
      } else if (d2 < second) {
        second = d2;
      }
    }
    auto it = labels_.find(tr.id);
    if (it != labels_.end()) {
      const PointInnovation in = pointInnovation(ekf_, landmarks_[static_cast<std::size_t>(it->second.landmark)], assoc);
      const double d2 = in.mahalanobis2 - gateOf(in);
      // A held map edge is kept while it stays in the gate and no other edge fits clearly better: a label
      // held against a better fit locks the filter onto its own error (each update moves the estimate so
      // that the same wrong labels stay in their gates).
      if (d2 <= 0.0 && !(best_l != it->second.landmark && d2 - best >= o_.ambiguity_margin)) {
        it->second.failures = 0;
        cand.push_back({true, in.mahalanobis2, k, it->second.landmark, upd});
        if (ranged) ++res.consistent;
        continue;
      }
      if (d2 <= 0.0 || ++it->second.failures >= o_.label_max_failures) {
        labels_.erase(it);
      } else {
        continue;
      }
    }
    if (ranged && best_l >= 0 && best <= 0.0) ++res.consistent;
    if (best_l < 0 || best > 0.0 || second - best < o_.ambiguity_margin) continue;
    cand.push_back({false, best, k, best_l, upd});
  }

  // One track per map edge: held labels first, then the better fit.
  std::sort(cand.begin(), cand.end(), [](const Candidate& a, const Candidate& b) {
    return std::tie(b.labelled, a.d2, a.track) < std::tie(a.labelled, b.d2, b.track);
  });
  std::vector<char> taken(landmarks_.size(), 0);
  std::vector<Candidate> assoc;
  for (const Candidate& c : cand) {
    if (taken[static_cast<std::size_t>(c.landmark)]) continue;
    taken[static_cast<std::size_t>(c.landmark)] = 1;
    assoc.push_back(c);
    labels_[tracks[c.track].id].landmark = c.landmark;
  }

  // Section 3.3: the reference edges, then sequential corrections re-gated at the current estimate.
  std::vector<ReferenceCandidate> refs;
  refs.reserve(assoc.size());
  for (const Candidate& c : assoc) {
    const auto m = observePoint(ekf_.mean, landmarks_[static_cast<std::size_t>(c.landmark)]);
    refs.push_back({c.update.bearing_rad, m.range_m, tracks[c.track].hits});
  }
  std::optional<double> motion;
  if (std::hypot(increment.x, increment.y) > 1e-3) motion = std::atan2(increment.y, increment.x);
  const auto chosen = selectReferenceEdges(refs, motion, o_.selection);

  for (std::size_t i : chosen) {
    const Candidate& c = assoc[i];
    const PointInnovation in = pointInnovation(ekf_, landmarks_[static_cast<std::size_t>(c.landmark)], c.update);
    if (in.mahalanobis2 > gateOf(in)) continue;
    ekf_ = applyInnovation(ekf_, in);
    ++res.used;
  }

  // Recovery: lost after several inconsistent frames in a row; then re-localized from the map alone.
  if (o_.recovery.enabled) {
    if (static_cast<int>(res.ranged) >= o_.recovery.min_ranged_tracks) {
      if (static_cast<double>(res.consistent) < o_.recovery.min_consistent_share * static_cast<double>(res.ranged)) {
        ++inconsistent_run_;
      } else {
        inconsistent_run_ = 0;
        lost_ = false;
        agreeing_ = 0;
      }
    }
    if (inconsistent_run_ >= o_.recovery.lost_frames) lost_ = true;
    if (lost_) res.relocalized = recover(odometry, edges);
  }
  res.lost = lost_;
  res.pose = ekf_.pose();
  res.cov = ekf_.cov;
  res.detections = edges.size();
  res.tracks = tracks.size();
  res.associated = assoc.size();
  return res;
}

bool OmniLocalizer::recover(const Pose2& odometry, const std::vector<EdgeObservation>& edges) {
  RelocalizationOptions ro = o_.recovery.relocalization;
  // The measurement model is the localizer's own.
  ro.bearing_sigma_rad = o_.bearing_sigma_rad;
  ro.distance_sigma_floor_m = o_.distance_sigma_floor_m;
  ro.distance_sigma_rel = o_.distance_sigma_rel;
  ro.distance_sigma_quad_per_m = o_.distance_sigma_quad_per_m;
  std::vector<EdgeObservation> z = edges;
  if (!o_.use_distance)
    for (auto& e : z) e.distance_m.reset();
  const auto r = relocalize(landmarks_, z, ro);
  if (!r) {
    agreeing_ = 0;
    return false;
  }
  bool agrees = false;
  if (agreeing_ > 0) {
    const Pose2 predicted = pending_pose_ * relativePose(pending_odometry_, odometry);
    const Pose2 d = relativePose(predicted, r->pose);
    agrees = std::hypot(d.x, d.y) <= o_.recovery.agree_position_m && std::abs(d.theta) <= o_.recovery.agree_heading_rad;
  }
  agreeing_ = agrees ? agreeing_ + 1 : 1;
  pending_pose_ = r->pose;
  pending_odometry_ = odometry;
  if (agreeing_ < o_.recovery.confirm_frames) return false;
  const double sxy = o_.recovery.restart_sigma_xy_m, st = o_.recovery.restart_sigma_theta_rad;
  ekf_ = PoseEkfState::at(r->pose, r->cov + Eigen::Vector3d(sxy * sxy, sxy * sxy, st * st).asDiagonal().toDenseMatrix());
  labels_.clear();
  lost_ = false;
  inconsistent_run_ = 0;
  agreeing_ = 0;
  return true;
}

}  // namespace selfloc::omni
