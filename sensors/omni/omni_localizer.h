#pragma once
// Self-localization with the omnidirectional sensor (paper section 3.3): the robot's pose in a map of
// known vertical edges, from the radial edges of each frame and the odometry between frames.
//
// Per frame: the pose EKF (engine/localization/pose_ekf.h) predicts through the odometry increment;
// the edge tracker associates the frame's edges to tracks; each persistent track is associated to a
// map edge by its bearing and its distance (measured at the floor contact or triangulated over the
// track, eqs. 13-20), gated by the Mahalanobis distance and rejected when a second map edge fits
// nearly as well; a track keeps its map edge while it stays in the gate; the section 3.3 selection
// picks the reference edges (near, lateral, spread in azimuth, persistent) whose bearings and
// distances correct the pose. The map has no ids: association is part of the job, and detections that
// are clutter or edges missing from the map fail the gates.
#include <Eigen/Core>
#include <cstddef>
#include <unordered_map>
#include <vector>

#include "engine/localization/pose_ekf.h"
#include "engine/geometry/pose2.h"
#include "sensors/omni/edge_tracker.h"
#include "sensors/omni/relocalization.h"
#include "sensors/omni/triangulation.h"

namespace selfloc::omni {

// When the pose filter is lost and how it finds itself again. A frame tests the filter when enough
// persistent tracks carry a distance (measured at the floor contact or triangulated): the filter is
// consistent when their innovations against the map fit the gates. Lost after `lost_frames`
// inconsistent frames in a row; then every frame is re-localized from the map alone
// (sensors/omni/relocalization.h), and the filter restarts at the re-localized pose once
// `confirm_frames` consecutive answers agree through the odometry.
struct OmniRecoveryOptions {
  bool enabled = true;
  int min_ranged_tracks = 3;          // a frame tests the filter only with this many ranged tracks
  double min_consistent_share = 0.34; // ... and is inconsistent when fewer of them fit a map edge
  int lost_frames = 4;                // inconsistent frames in a row: lost
  int confirm_frames = 2;             // re-localizations on consecutive frames that must agree ...
  double agree_position_m = 0.15;     // ... to within these
  double agree_heading_rad = 0.07;
  double restart_sigma_xy_m = 0.05;   // the restarted filter's uncertainty (at least the re-localization's)
  double restart_sigma_theta_rad = 0.02;
  RelocalizationOptions relocalization;
  void validate() const;              // InvalidArgument naming the field
};

struct OmniLocalizerOptions {
  EdgeTrackerOptions tracker;
  OdometryNoise odometry;                 // the pose prediction's increment noise
  double initial_sigma_xy_m = 0.02;       // initial_pose.txt is the truth, up to this
  double initial_sigma_theta_rad = 0.0087;
  double bearing_sigma_rad = 0.0122;      // 0.7 deg: detector noise plus the edge's own width
  bool use_distance = true;               // floor-contact distances in the update (else only bearings)
  double distance_sigma_floor_m = 0.01;   // sigma(D) = floor + rel D + quad D^2: the mirrors' radial
  double distance_sigma_rel = 0.02;       // resolution falls with distance (paper 3.2: about 2%)
  double distance_sigma_quad_per_m = 0.01;
  double min_landmark_range_m = 0.15;     // map edges considered for association ...
  double max_landmark_range_m = 8.0;      // ... lie within these distances of the predicted pose
  double gate_probability = 0.99;         // chi-square gate of a track against a map edge
  double ambiguity_margin = 4.0;          // the runner-up's Mahalanobis^2 must exceed the best by this
  int min_track_hits = 2;                 // a track is used from this many hits on (persistence)
  int label_max_failures = 2;             // a track forgets its map edge after this many failed gates
  int triangulation_views = 8;            // views of a track's history triangulated for its distance
  double triangulated_range_max_rel_sigma = 0.3;  // a triangulated distance helps association only if
                                                  // its sigma is below this fraction of the distance
  TriangulationOptions triangulation;
  ReferenceSelectionOptions selection;
  OmniRecoveryOptions recovery;
  void validate() const;  // InvalidArgument naming the field
};

// What one frame did.
struct OmniFrameResult {
  Pose2 pose;  // map frame
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  std::size_t detections = 0;
  std::size_t tracks = 0;      // alive after the frame
  std::size_t associated = 0;  // tracks associated to a map edge
  std::size_t used = 0;        // of these, corrections applied (section 3.3 selection, re-gated)
  std::size_t ranged = 0;      // persistent tracks with a distance that tested the filter ...
  std::size_t consistent = 0;  // ... and of these, those that fit a map edge within the gate
  bool lost = false;           // the filter is lost after this frame (OmniRecoveryOptions)
  bool relocalized = false;    // this frame restarted the filter at a re-localized pose
};

class OmniLocalizer {
 public:
  // `landmarks`: the map's vertical edges (map frame, no ids); `initial_pose`: the robot's map pose at
  // the first frame, the map pose of the odometry origin.
  OmniLocalizer(std::vector<Vec2> landmarks, const Pose2& initial_pose, OmniLocalizerOptions options = {});

  // One frame: its time, the dead-reckoned odometry pose, its edges. Frames come in order.
  OmniFrameResult step(double t, const Pose2& odometry, const std::vector<EdgeObservation>& edges);

  const EdgeTracker& tracker() const { return tracker_; }
  const PoseEkfState& state() const { return ekf_; }
  bool lost() const { return lost_; }
  // The map edge (index into the landmarks) a live track is held to, -1 when none.
  int landmarkOf(int track_id) const;

 private:
  struct Label {
    int landmark = -1;
    int failures = 0;
  };
  OmniLocalizerOptions o_;
  std::vector<Vec2> landmarks_;
  Pose2 initial_pose_;
  EdgeTracker tracker_;
  PoseEkfState ekf_;
  std::optional<Pose2> last_odometry_;
  std::unordered_map<int, Label> labels_;
  std::size_t frame_ = 0;
  // Recovery: inconsistent frames in a row, whether lost, and the re-localizations that agree so far
  // (the last one and the odometry pose of its frame).
  int inconsistent_run_ = 0;
  bool lost_ = false;
  int agreeing_ = 0;
  Pose2 pending_pose_, pending_odometry_;
  // Re-localizes from this frame's detections (distances measured or triangulated by their tracks);
  // true when the filter restarted.
  bool recover(const Pose2& odometry, const std::vector<EdgeObservation>& edges);
};

}  // namespace selfloc::omni
