#pragma once
// Tracking of radial (vertical) edges over time, paper section 3.3 and Figure 10: at each frame the
// detected azimuths are associated to the edges already tracked or start new tracks, and each track is
// filtered by a Kalman filter on its azimuth.
//
// The track's state is its azimuth phi and its inverse distance rho = 1 / D in the current robot frame.
// Between two frames the odometry increment moves the edge as eqs. 13-15 say, so the predicted azimuth
// is eq. 17: tan phi(t) = (Y1 + V(t)) / (X1 + U(t)), the arctangent curve of the paper when the robot
// does not rotate, with the rotation added. The inverse distance is the hidden second state that
// bends the curve; it is observed through the edge's floor-contact distance where the mirror images it,
// and through the curve itself otherwise (a recursive triangulation). The inverse distance, unlike the
// distance, stays Gaussian for far edges and for edges first seen without a floor contact.
#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <vector>

#include "engine/localization/pose_ekf.h"
#include "engine/geometry/pose2.h"

namespace selfloc::omni {

// One radial edge of one frame, as `omni edges` reports it.
struct EdgeObservation {
  double azimuth_rad = 0.0;          // robot frame, counter-clockwise from forward
  std::optional<double> distance_m;  // floor-contact distance from the axis, when imaged
  double strength = 1.0;
};

struct EdgeTrackerOptions {
  double azimuth_sigma_rad = 0.0087;        // detector azimuth noise (0.5 deg: the detection target)
  double azimuth_process_sigma_rad = 0.0035;  // per frame: what the motion model misses (vibration)
  double distance_sigma_rel = 0.02;         // paper 3.2: about 2% in distance
  double distance_sigma_floor_m = 0.01;
  double initial_inverse_distance_per_m = 0.3;        // an edge first seen without a floor contact
  double initial_inverse_distance_sigma_per_m = 0.35;  // ... is somewhere beyond about 1.5 m
  double max_inverse_distance_per_m = 5.0;  // nothing is nearer than 0.2 m: that is the robot
  OdometryNoise odometry;                   // noise of the increments that predict the tracks
  double gate_probability = 0.997;          // chi-square gate of a detection against a track
  double max_gate_rad = 0.14;               // and at most 8 deg away, however uncertain the track
  double min_birth_separation_rad = 0.017;  // no new track within 1 deg of a track's prediction
  int confirm_hits = 3;                     // hits before a track counts as an edge (persistence)
  int tentative_max_misses = 1;             // a track not yet confirmed dies at this many misses
  int max_misses = 4;                       // a confirmed track dies after this many misses in a row
  int common_rotation_min_tracks = 3;       // correct all predictions by the tracks' median offset when
                                            // at least this many confirmed tracks agree (0: never)
  bool keep_finished = false;               // keep dead tracks (with their history) for plotting
  void validate() const;                    // InvalidArgument naming the field
};

// One detection that a track took.
struct TrackObservation {
  std::size_t frame = 0;
  double t = 0.0;
  Pose2 odometry;  // the robot's dead-reckoned pose at that frame
  double azimuth_rad = 0.0;
  std::optional<double> distance_m;
};

// The Kalman state of one track: (azimuth rad, inverse distance 1/m) in the current robot frame.
struct TrackState {
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  Eigen::Matrix2d P = Eigen::Matrix2d::Identity();
};

struct EdgeTrack {
  int id = 0;
  TrackState state;
  int hits = 0;
  int misses = 0;  // consecutive
  bool confirmed = false;
  std::size_t born_frame = 0;
  std::size_t last_frame = 0;   // last frame with a hit
  int detection = -1;           // index of this frame's detection it took, -1 when missed
  std::vector<TrackObservation> history;

  double azimuth() const { return state.x(0); }
  double inverseDistance() const { return state.x(1); }
};

// --- The per-track filter as pure functions --------------------------------------------------------

TrackState initTrack(const EdgeObservation& z, const EdgeTrackerOptions& o);

// Moves the state through the increment `u` (the new robot frame in the old one, covariance Q), then
// adds the azimuth process noise: eq. 17 with rotation, linearized.
TrackState predictTrack(const TrackState& s, const Pose2& u, const Eigen::Matrix3d& Q, const EdgeTrackerOptions& o);

// The innovation of a detection: azimuth, then inverse distance when the detection has a distance.
struct TrackInnovation {
  using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 2, 1>;
  using Mat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 2, 2>;
  Vec nu;
  Mat S;
  Mat R;
  double mahalanobis2 = 0.0;       // over all rows
  double azimuth_mahalanobis2 = 0.0;  // the azimuth row alone
  int dof() const { return static_cast<int>(nu.size()); }
};
TrackInnovation trackInnovation(const TrackState& s, const EdgeObservation& z, const EdgeTrackerOptions& o);
TrackState updateTrack(const TrackState& s, const TrackInnovation& in, const EdgeTrackerOptions& o);

// --- The tracker ------------------------------------------------------------------------------------

class EdgeTracker {
 public:
  explicit EdgeTracker(EdgeTrackerOptions options = {});

  // One frame: `odometry` is the dead-reckoned pose at this frame in a fixed frame (the first call only
  // sets the origin of the increments). Predicts every track, associates the detections one to one
  // (nearest in Mahalanobis distance first, confirmed tracks before tentative ones), corrects, starts
  // tracks for the detections left over and ends tracks missed too often.
  void step(std::size_t frame, double t, const Pose2& odometry, const std::vector<EdgeObservation>& detections);

  const std::vector<EdgeTrack>& tracks() const { return tracks_; }      // alive, by id
  const std::vector<EdgeTrack>& finished() const { return finished_; }  // dead (keep_finished only)
  // For each detection of the last step: the id of the track that took it (a new track's id for a
  // birth, -1 when suppressed next to an existing track).
  const std::vector<int>& assignment() const { return assignment_; }
  const EdgeTrackerOptions& options() const { return o_; }
  const Pose2& lastIncrement() const { return last_increment_; }
  // The common rotation (rad) applied to the last step's predictions.
  double lastRotationCorrection() const { return last_rotation_correction_; }

 private:
  EdgeTrackerOptions o_;
  std::vector<EdgeTrack> tracks_;
  std::vector<EdgeTrack> finished_;
  std::vector<int> assignment_;
  std::optional<Pose2> last_odometry_;
  Pose2 last_increment_;
  double last_rotation_correction_ = 0.0;
  int next_id_ = 0;
};

}  // namespace selfloc::omni
