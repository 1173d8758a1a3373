#pragma once
// One robot's localization against a served map: the per-stream state of the live service. Each
// frame is tracked from the last pose moved by the odometry increment and registered on the map's
// wall points; at start-up, on request, and when tracking fails, the frame is relocalized globally
// by the voting localizer (paper section 2.4) and refined on the same points. No gRPC here: the
// server (robot/service/localization_server.h) owns one session per stream and calls process() for
// each frame, one at a time. Sessions share only the read-only map, so any number run in parallel.
#include <Eigen/Core>
#include <cstddef>
#include <deque>
#include <memory>
#include <optional>

#include "engine/geometry/partial_map.h"
#include "engine/points/point_map.h"
#include "engine/geometry/pose2.h"
#include "robot/service/service_map.h"
#include "robot/service/service_options.h"
#include "sensors/laser/scan.h"

namespace selfloc::service {

enum class EstimateKind { Tracked, Relocalized, Lost };
const char* kindName(EstimateKind k);

struct SessionFrame {
  laser::LaserScan scan;          // checked by the caller (checkScan)
  std::optional<Pose2> odometry;  // odom frame; absent: the last motion is the guess
  bool relocalize = false;        // forget the track first
};

struct SessionEstimate {
  EstimateKind kind = EstimateKind::Lost;
  std::optional<Pose2> pose;      // T_map_robot; for Lost the prediction (absent before the first fix)
  std::optional<Eigen::Matrix3d> covariance;  // (x, y, theta), map frame
  double inlier_fraction = 0.0;   // returns that agree with the map at `pose`
  // Tracked: the inlier fraction. Relocalized: 1 - (inliers of the best refined candidate farther
  // than 0.5 m or 10 degrees from the winner) / (the winner's), 0 when two places explain the scan
  // equally.
  double confidence = 0.0;
};

// Throws InvalidArgument (a message naming the field) for a scan the service cannot use: no ray,
// more than `max_rays`, a NaN / infinite / negative range, a non-finite or zero angle increment, a
// range_min / range_max that is not finite or not ordered, a non-finite laser offset.
void checkScan(const laser::LaserScan& scan, std::size_t max_rays);

// Global relocalization of one scan with no prior: the voting localizer's candidates refined on the
// wall points. nullopt when none reaches options.relocalize_min_inliers.
std::optional<SessionEstimate> relocalizeScan(const ServiceMap& map, const laser::LaserScan& scan,
                                              const TrackerOptions& options);

// A relocalization taken out of a session, to run on another thread (runRelocalization, which only
// reads the map) while the session answers the next frames LOST; adopt() then gives the session its
// result. The frame it was made for, and those before it since the track was lost, as one partial map.
struct RelocalizationJob {
  PartialMap partial;   // the frame's frame
  ScanPoints points;
  std::optional<Pose2> odometry;   // the frame's
  std::optional<Pose2> predicted;  // the frame's odometry prediction (absent before the first fix)
  std::size_t scans = 0;           // frames in it
};

std::optional<SessionEstimate> runRelocalization(const ServiceMap& map, const RelocalizationJob& job,
                                                 const TrackerOptions& options);

class LocalizationSession {
 public:
  LocalizationSession(std::shared_ptr<const ServiceMap> map, TrackerOptions options);
  // track() then, when it asks for it, relocalize(): the server runs the two on different threads so
  // that a robot's relocalization never holds up the others' tracking.
  SessionEstimate process(const SessionFrame& frame);
  // Tracks the frame on the map: the estimate, or nullopt when the frame is to be relocalized (at
  // start-up, on request, after lost_after failures); then call relocalize() with the same frame
  // before the next one.
  std::optional<SessionEstimate> track(const SessionFrame& frame);
  SessionEstimate relocalize(const SessionFrame& frame);
  // relocalize() in two halves: the job for the frame track() declined, and its result (true when
  // it gave a pose: the session tracks again, and its next tracked answer says Relocalized).
  RelocalizationJob relocalizationJob(const SessionFrame& frame);
  bool adopt(const std::optional<SessionEstimate>& result, const RelocalizationJob& job);
  bool tracking() const { return tracking_; }

 private:
  std::shared_ptr<const ServiceMap> map_;
  TrackerOptions options_;
  bool tracking_ = false;
  bool fresh_fix_ = false;  // adopted a relocalization that no answer has reported yet
  std::size_t failures_ = 0;
  std::optional<Pose2> pose_;        // last estimate (the prediction while lost)
  std::optional<Pose2> last_odom_;
  Pose2 last_motion_;                // robot frame, for frames without odometry
  // What track() computed for the frame relocalize() finishes.
  struct Pending {
    std::optional<Pose2> predicted;
    PartialMap partial;
    ScanPoints points;
  };
  std::optional<Pending> pending_;
  // The frames since the track was lost (or since the start), newest last, at most
  // options_.relocalize_scans: a relocalization localizes them together, placed by their odometry.
  struct Seen {
    PartialMap partial;
    ScanPoints points;
    std::optional<Pose2> odometry;
  };
  std::deque<Seen> history_;
};

}  // namespace selfloc::service
