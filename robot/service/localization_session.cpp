#include "robot/service/localization_session.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "engine/error.h"
#include "engine/geometry/free_space.h"
#include "engine/points/point_map.h"
#include "sensors/laser/segment_extraction.h"

namespace selfloc::service {

const char* kindName(EstimateKind k) {
  switch (k) {
    case EstimateKind::Tracked: return "tracked";
    case EstimateKind::Relocalized: return "relocalized";
    case EstimateKind::Lost: return "lost";
  }
  return "?";
}

void TrackerOptions::validate() const {
  match.validate();
  extraction.validate();
  auto fraction = [](double v, const char* name) {
    if (!(v >= 0 && v <= 1)) throw InvalidArgument(std::string("tracker ") + name + " must be in [0, 1]");
  };
  fraction(min_inliers, "min_inliers");
  fraction(relocalize_min_inliers, "relocalize_min_inliers");
  if (!(max_correction_m > 0 && max_correction_rad > 0 && odometry_sigma_m > 0 && odometry_sigma_rad > 0))
    throw InvalidArgument("tracker max_correction_* and odometry_sigma_* must be > 0");
  if (lost_after < 1) throw InvalidArgument("tracker lost_after must be >= 1");
  if (relocalize_candidates < 1) throw InvalidArgument("tracker relocalize_candidates must be >= 1");
  if (relocalize_scans < 1) throw InvalidArgument("tracker relocalize_scans must be >= 1");
  if (relocalize_min_scans < 1 || relocalize_min_scans > relocalize_scans)
    throw InvalidArgument("tracker relocalize_min_scans must be in [1, relocalize_scans]");
  fraction(relocalize_min_confidence, "relocalize_min_confidence");
  if (!(relocalize_conflict_per_m >= 0) || !(relocalize_conflict_margin_m >= 0))
    throw InvalidArgument("tracker relocalize_conflict_per_m and relocalize_conflict_margin_m must be >= 0");
}

void checkScan(const laser::LaserScan& s, std::size_t max_rays) {
  if (s.ranges.empty()) throw InvalidArgument("scan has no ray");
  if (s.ranges.size() < 2) throw InvalidArgument("scan has 1 ray: at least 2 are needed");
  if (s.ranges.size() > max_rays)
    throw InvalidArgument("scan has " + std::to_string(s.ranges.size()) + " rays, more than the server's limit of " +
                          std::to_string(max_rays));
  if (!std::isfinite(s.angle_min) || !std::isfinite(s.angle_increment) || s.angle_increment == 0)
    throw InvalidArgument("scan angle_min and angle_increment must be finite, the increment non-zero");
  if (std::abs(s.angle_increment) * static_cast<double>(s.ranges.size() - 1) > 2 * M_PI + 1e-9)
    throw InvalidArgument("scan fan is wider than 360 degrees");
  if (!std::isfinite(s.range_min) || !std::isfinite(s.range_max) || s.range_min < 0 || !(s.range_max > s.range_min))
    throw InvalidArgument("scan range_min and range_max must be finite with 0 <= range_min < range_max");
  if (!std::isfinite(s.laser_offset.x) || !std::isfinite(s.laser_offset.y) || !std::isfinite(s.laser_offset.theta))
    throw InvalidArgument("scan laser_offset must be finite");
  for (std::size_t k = 0; k < s.ranges.size(); ++k)
    if (!std::isfinite(s.ranges[k]) || s.ranges[k] < 0)
      throw InvalidArgument("scan range " + std::to_string(k) + " is " + std::to_string(s.ranges[k]) +
                            ": ranges must be finite and >= 0");
}

namespace {

std::optional<Eigen::Matrix3d> covarianceOf(const PointMatchResult& pm) {
  if (pm.hessian.determinant() <= 1e-12) return std::nullopt;
  // The refinement's Hessian counts every inlier once; their spread around the lines is the noise.
  const double sigma = std::max(pm.rms, 0.01);
  return Eigen::Matrix3d(sigma * sigma * pm.hessian.inverse());
}

bool far(const Pose2& a, const Pose2& b, double metres, double radians) {
  return std::hypot(a.x - b.x, a.y - b.y) > metres || std::abs(wrapAngle(a.theta - b.theta)) > radians;
}

std::optional<SessionEstimate> relocalizePoints(const ServiceMap& map, const PartialMap& partial,
                                                const ScanPoints& points, const TrackerOptions& options) {
  if (partial.segments.empty() || points.size() == 0) return std::nullopt;
  std::vector<LocalizationCandidate> candidates;
  const LocalizationResult r = map.localizer->localize(partial, &candidates);
  if (!r.found) return std::nullopt;
  std::vector<Pose2> starts{r.pose};
  for (const auto& c : candidates) {
    if (starts.size() >= options.relocalize_candidates) break;
    starts.push_back(c.pose);
  }
  // Each start refined on the wall points and scored by the returns that agree, less the map's walls
  // the scan sees through: in a corridor the pose turned half round holds as many returns as the
  // truth, but not the corridor's far end.
  std::vector<PointMatchResult> refined;
  std::vector<double> score;
  for (const Pose2& s : starts) {
    PointMatchResult pm = matchScanToMap(*map.points, points, s, options.match);
    if (!pm.ok) continue;
    const double seen_through = freeSpaceConflict(partial.free_space, map.segments, pm.T_map_scan.inverse(),
                                                  options.relocalize_conflict_margin_m, 0.1);
    score.push_back(pm.inlier_fraction - options.relocalize_conflict_per_m * seen_through);
    refined.push_back(pm);
  }
  if (refined.empty()) return std::nullopt;
  // The best score wins; ties go to the earlier start (the localizer's order).
  std::size_t best = 0;
  for (std::size_t k = 1; k < refined.size(); ++k)
    if (score[k] > score[best]) best = k;
  const PointMatchResult& w = refined[best];
  if (w.inlier_fraction < options.relocalize_min_inliers) return std::nullopt;
  double runner_up = -1.0;
  for (std::size_t k = 0; k < refined.size(); ++k)
    if (far(refined[k].T_map_scan, w.T_map_scan, 0.5, 0.1745329252)) runner_up = std::max(runner_up, score[k]);
  SessionEstimate e;
  e.kind = EstimateKind::Relocalized;
  e.pose = w.T_map_scan;
  e.covariance = covarianceOf(w);
  e.inlier_fraction = w.inlier_fraction;
  e.confidence = score[best] > 0 ? std::clamp(1.0 - std::max(runner_up, 0.0) / score[best], 0.0, 1.0) : 0.0;
  return e;
}

}  // namespace

std::optional<SessionEstimate> relocalizeScan(const ServiceMap& map, const laser::LaserScan& scan,
                                              const TrackerOptions& options) {
  const PartialMap partial = laser::extractPartialMap(scan, options.extraction);
  return relocalizePoints(map, partial, scanPoints(partial.free_space), options);
}

LocalizationSession::LocalizationSession(std::shared_ptr<const ServiceMap> map, TrackerOptions options)
    : map_(std::move(map)), options_(std::move(options)) {
  if (!map_) throw InvalidArgument("LocalizationSession: no map");
  options_.validate();
}

SessionEstimate LocalizationSession::process(const SessionFrame& frame) {
  if (auto e = track(frame)) return *e;
  return relocalize(frame);
}

std::optional<SessionEstimate> LocalizationSession::track(const SessionFrame& frame) {
  if (frame.relocalize) tracking_ = false;
  // The prediction: the last pose moved by the odometry increment (or by the last motion).
  std::optional<Pose2> predicted;
  if (pose_) {
    Pose2 step = last_motion_;
    if (frame.odometry && last_odom_) step = relativePose(*last_odom_, *frame.odometry);
    predicted = *pose_ * step;
  }
  if (frame.odometry) last_odom_ = frame.odometry;
  const Pose2 previous = pose_.value_or(Pose2());

  Pending p;
  p.predicted = predicted;
  p.partial = laser::extractPartialMap(frame.scan, options_.extraction);
  p.points = scanPoints(p.partial.free_space);
  SessionEstimate out;
  if (tracking_ && predicted && p.points.size() > 0) {
    const PosePrior prior{*predicted, options_.odometry_sigma_m, options_.odometry_sigma_rad};
    const PointMatchResult pm = matchScanToMap(*map_->points, p.points, *predicted, options_.match, prior);
    if (pm.ok && pm.inlier_fraction >= options_.min_inliers &&
        !far(pm.T_map_scan, *predicted, options_.max_correction_m, options_.max_correction_rad)) {
      out.kind = fresh_fix_ ? EstimateKind::Relocalized : EstimateKind::Tracked;
      fresh_fix_ = false;
      out.pose = pm.T_map_scan;
      out.covariance = covarianceOf(pm);
      out.inlier_fraction = out.confidence = pm.inlier_fraction;
      last_motion_ = relativePose(previous, *out.pose);
      pose_ = out.pose;
      failures_ = 0;
      history_.clear();
      return out;
    }
    // The frames of the lost track may be from elsewhere (a kidnap): start the history afresh.
    if (failures_ == 0) history_.clear();
    if (++failures_ < options_.lost_after) {
      out.kind = EstimateKind::Lost;
      out.pose = pose_ = predicted;
      return out;
    }
  }
  if (frame.relocalize) history_.clear();
  history_.push_back(Seen{p.partial, p.points, frame.odometry});
  while (history_.size() > options_.relocalize_scans) history_.pop_front();
  pending_ = std::move(p);
  return std::nullopt;
}

RelocalizationJob LocalizationSession::relocalizationJob(const SessionFrame& frame) {
  if (!pending_) {  // called without track(): take the frame as it is
    if (track(SessionFrame{frame.scan, frame.odometry, true})) throw InvalidArgument("relocalizationJob: frame tracked");
  }
  Pending p = std::move(*pending_);
  pending_.reset();
  RelocalizationJob job;
  job.predicted = p.predicted;
  // Lost frames carry the odometry prediction on, so that the next one predicts from it.
  if (p.predicted) pose_ = p.predicted;
  job.odometry = frame.odometry;
  job.scans = history_.size();
  // The frames seen since the track was lost, placed around this one by their odometry.
  job.partial = std::move(p.partial);
  job.points = std::move(p.points);
  for (std::size_t k = 0; k + 1 < history_.size(); ++k) {
    const Seen& h = history_[k];
    if (!h.odometry || !frame.odometry) continue;
    const Pose2 T = relativePose(*frame.odometry, *h.odometry);
    for (const Segment& s : h.partial.segments) job.partial.segments.push_back(s.transformed(T));
    const ScanPoints moved = h.points.transformed(T);
    job.points.points.insert(job.points.points.end(), moved.points.begin(), moved.points.end());
    job.points.view.insert(job.points.view.end(), moved.view.begin(), moved.view.end());
  }
  return job;
}

std::optional<SessionEstimate> runRelocalization(const ServiceMap& map, const RelocalizationJob& job,
                                                 const TrackerOptions& options) {
  if (job.odometry && job.scans < options.relocalize_min_scans) return std::nullopt;
  auto r = relocalizePoints(map, job.partial, job.points, options);
  if (r && r->confidence < options.relocalize_min_confidence && job.scans < options.relocalize_scans)
    r.reset();  // ambiguous: wait for the next frame to tell the places apart
  return r;
}

bool LocalizationSession::adopt(const std::optional<SessionEstimate>& result, const RelocalizationJob& job) {
  if (!result || !result->pose) return false;
  history_.clear();
  tracking_ = true;
  failures_ = 0;
  last_motion_ = Pose2();
  // The fix is for the job's frame: carried to the last frame seen by the odometry since.
  pose_ = result->pose;
  if (job.odometry && last_odom_) pose_ = *result->pose * relativePose(*job.odometry, *last_odom_);
  fresh_fix_ = true;
  return true;
}

SessionEstimate LocalizationSession::relocalize(const SessionFrame& frame) {
  const RelocalizationJob job = relocalizationJob(frame);
  const auto r = runRelocalization(*map_, job, options_);
  if (adopt(r, job)) {
    fresh_fix_ = false;
    return *r;
  }
  tracking_ = false;
  SessionEstimate out;
  out.kind = EstimateKind::Lost;
  out.pose = pose_ = job.predicted;
  return out;
}

}  // namespace selfloc::service
