#pragma once
// Scan-to-map registration on raw laser returns. The corner matcher finds the right basin; the pose
// inside it is only as good as the segments' fits (a few centimetres on a 1 m step). A map of the
// returns of several scans, each return with the line through its neighbours, pins a new scan down to
// about a centimetre: many more points than one scan, lines fitted across scans, and clutter the
// segments drop (door frames, legs) to fix a corridor position.
//
// Every return knows which side it was seen from (the direction back to its sensor), so the two faces
// of a thin wall are never matched to each other.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/free_space.h"
#include "engine/pose2.h"

namespace selfloc {

// The valid returns of one scan, in its map frame, with the unit direction from each back to the sensor.
struct ScanPoints {
  std::vector<Vec2> points;
  std::vector<Vec2> view;
  std::size_t size() const { return points.size(); }
  ScanPoints transformed(const Pose2& T) const;
};

// The returns of `free` (range > 0), in the frame of the map that holds `free`.
ScanPoints scanPoints(const FreeSpace& free);

struct PointMapOptions {
  // Returns are averaged per square voxel of this side (metres) and per facing (the quadrant of the
  // view direction): density no longer grows with the number of scans that saw a wall, and noise
  // averages out.
  double voxel = 0.03;
  // A point's line is the principal axis of the map points within this radius (metres) that face
  // the same way; it needs this many of them, and a spread across the line (standard deviation)
  // below `max_thickness` (metres) so that clutter gets no line.
  double normal_radius = 0.2;
  std::size_t normal_min_points = 4;
  double max_thickness = 0.05;
  // Nearest-point look-ups search the cells of this side (metres) within the gate.
  double cell = 0.3;
  void validate() const;  // throws InvalidArgument
};

// Points with their facing and line normal (zero when the neighbourhood is not a line), with a grid
// for nearest look-ups. Deterministic: built in input order, voxels in key order.
class PointMap {
 public:
  PointMap(const std::vector<ScanPoints>& scans, const PointMapOptions& options = {});
  std::size_t size() const { return p_.size(); }
  const Vec2& point(std::size_t k) const { return p_[k]; }
  const Vec2& normal(std::size_t k) const { return n_[k]; }  // oriented toward the sensor side
  const Vec2& view(std::size_t k) const { return v_[k]; }
  // Index of the nearest point within `gate` that faces `view` (positive dot product), -1 when none.
  // `with_normal`: only points that have a line. Ties go to the lower index.
  long nearest(const Vec2& q, const Vec2& view, double gate, bool with_normal) const;

 private:
  void buildGrid();
  PointMapOptions options_;
  std::vector<Vec2> p_, v_, n_;
  double x0_ = 0, y0_ = 0;
  long nx_ = 0, ny_ = 0;
  std::vector<std::uint32_t> start_, items_;  // CSR cells, indices ascending within a cell
};

struct PointMatchOptions {
  // Gauss-Newton on point-to-line distances, the correspondence gate shrinking linearly from the
  // first to the second value (metres) over `iterations`, then `final_iterations` more at the last
  // gate (stopping early once a step is below `converged_*`).
  int iterations = 15;
  int final_iterations = 10;
  double max_distance_start = 0.3;
  double max_distance_end = 0.08;
  // Cauchy weights w = 1 / (1 + (r / c)^2): a wall that moved, a person, a mixed return at an edge
  // pull much less than the many returns that agree.
  double robust_scale = 0.03;  // metres
  // Levenberg damping (times the Hessian's largest diagonal entry): where the scene leaves a direction
  // unconstrained (a featureless corridor) the pose stays where it started along it.
  double damping = 0.03;
  double converged_translation = 1e-5;  // metres
  double converged_rotation = 1e-6;     // radians
  // A return agrees with the map when its line (or, without one, its nearest point) is within this.
  double inlier_distance = 0.05;  // metres
  void validate() const;  // throws InvalidArgument
};

struct PointMatchResult {
  Pose2 T_map_scan;                  // the scan's frame in the map's frame
  std::size_t correspondences = 0;   // returns with a line within the final gate
  std::size_t inliers = 0;           // returns that agree (inlier_distance)
  double inlier_fraction = 0.0;      // inliers / returns of the scan
  double rms = 0.0;                  // metres: rms point-to-line distance of the inliers
  // Sum of J^T J over the inliers in the last iteration, for a left perturbation of T_map_scan
  // (map-frame translation, then rotation): its smallest eigenvalue says how well the scene fixes
  // the pose (a corridor fixes one direction only).
  Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();
  bool ok = false;  // false when too few correspondences (T0 returned)
};

// Registers `scan` (its own frame) onto `map`, starting from T0 = T_map_scan.
PointMatchResult matchScanToMap(const PointMap& map, const ScanPoints& scan, const Pose2& T0,
                                const PointMatchOptions& options = {});

// Counts the returns of `scan`, moved by T_map_scan, that agree with the map (see PointMatchOptions).
std::size_t pointMapInliers(const PointMap& map, const ScanPoints& scan, const Pose2& T_map_scan,
                            double inlier_distance);

}  // namespace selfloc
