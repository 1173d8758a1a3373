#pragma once
// Triangulation of a vertical edge from its azimuths seen at several times and the odometry between
// them (paper section 3.2, eqs. 13-20), and the choice of the reference edges that localization relies
// on (section 3.3).
#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <vector>

#include "engine/geometry/pose2.h"

namespace selfloc::omni {

// Eq. 18 as the paper writes it: the robot translates without rotating; the edge is at (X1, Y1) in the
// robot frame at t1, and at t2 and t3 it is seen at azimuths q2 and q3 after the edge has moved by
// (U(i), V(i)) relative to the robot (eqs. 19-20: minus the robot's own displacement). nullopt when
// tan q2 = tan q3 (parallel rays) or an azimuth is at +-90 deg, where the tangents do not exist.
std::optional<Vec2> triangulateEq18(double q2, double q3, double U2, double V2, double U3, double V3);

// One sighting: the robot's pose in a common frame (e.g. odometry) and the edge's azimuth in the robot
// frame.
struct BearingView {
  Pose2 pose;
  double azimuth_rad = 0.0;
};

struct TriangulationOptions {
  double azimuth_sigma_rad = 0.0087;  // for the covariance of the result (0.5 deg)
  double min_parallax_rad = 0.035;    // rays closer than 2 deg to parallel fix no point
  int max_iterations = 10;            // Gauss-Newton on the azimuth residuals
  void validate() const;
};

struct Triangulation {
  Vec2 point = Vec2::Zero();                          // in the views' common frame
  Eigen::Matrix2d cov = Eigen::Matrix2d::Identity();  // from azimuth_sigma_rad, first order
  double rms_residual_rad = 0.0;                      // azimuth residual over the views
  double parallax_rad = 0.0;                          // the widest angle between two of the rays
  int iterations = 0;
};

// Least squares over all views (eq. 18 generalized to rotation and to any number of views: each view
// is the line through its robot position along its world azimuth), then Gauss-Newton on the azimuth
// residuals themselves, which the linear form weights by distance. nullopt when fewer than two views,
// the parallax is below min_parallax_rad, or the point falls behind a view.
std::optional<Triangulation> triangulate(const std::vector<BearingView>& views, const TriangulationOptions& o = {});

// --- Section 3.3: which edges to rely on ------------------------------------------------------------

struct ReferenceCandidate {
  double azimuth_rad = 0.0;  // robot frame
  double distance_m = 1.0;   // estimated
  int age_frames = 0;        // how long it has been tracked
};

struct ReferenceSelectionOptions {
  std::size_t max_references = 12;  // at most this many edges per frame
  int sectors = 8;                   // azimuth sectors over which to spread them evenly
  int min_age_frames = 2;            // only edges tracked for this long (persistence)
  double near_distance_m = 1.0;      // edges nearer than this score fully; farther ones as 1/D
  double ahead_weight = 0.3;         // score of an edge straight ahead or behind, vs 1 when lateral
  void validate() const;
};

// Section 3.3: persistent edges only, closer before farther, lateral before ahead of the motion
// (`motion_azimuth_rad`, the direction of travel in the robot frame; nullopt when standing still),
// spread evenly in azimuth: one from each sector in turn, best first. Returns indices into `c` in the
// order chosen; deterministic.
std::vector<std::size_t> selectReferenceEdges(const std::vector<ReferenceCandidate>& c,
                                              std::optional<double> motion_azimuth_rad,
                                              const ReferenceSelectionOptions& o = {});
double referenceScore(const ReferenceCandidate& c, std::optional<double> motion_azimuth_rad,
                      const ReferenceSelectionOptions& o);

}  // namespace selfloc::omni
