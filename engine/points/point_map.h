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
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "engine/geometry/free_space.h"
#include "engine/geometry/pose2.h"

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
// for nearest look-ups. Deterministic: built in input order, voxels in key order. Throws
// InvalidArgument for bad options or a point farther than about 3e7 voxels from the origin.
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
  // Square cells over the points' bounding box, in CSR form, indices ascending within a cell.
  struct Grid {
    double cell = 1.0, x0 = 0, y0 = 0;
    long nx = 0, ny = 0;
    std::vector<std::uint32_t> start, items;
    void build(const std::vector<Vec2>& p, double cell_size);
    // Calls f(index) for the points of the cells within `reach` cells of q's, in a fixed order.
    template <class F>
    void visit(const Vec2& q, long reach, F&& f) const {
      if (items.empty()) return;
      const long cx = static_cast<long>(std::floor((q.x() - x0) / cell));
      const long cy = static_cast<long>(std::floor((q.y() - y0) / cell));
      for (long y = std::max(0L, cy - reach); y <= std::min(ny - 1, cy + reach); ++y)
        for (long x = std::max(0L, cx - reach); x <= std::min(nx - 1, cx + reach); ++x) {
          const std::size_t c = static_cast<std::size_t>(y * nx + x);
          for (std::uint32_t it = start[c]; it < start[c + 1]; ++it) f(items[it]);
        }
    }
  };
  PointMapOptions options_;
  std::vector<Vec2> p_, v_, n_;
  Grid grid_;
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
  // A return with no line within the gate is pulled onto its nearest map point with this weight
  // (relative to a point-to-line residual; 0: such returns are left out). Small, because sparse far
  // returns matched point to point pull towards the pose they were sampled from, which along a
  // featureless corridor is the previous scan's.
  double point_to_point_weight = 0.1;
  // Levenberg damping, times the Hessian's larger translation entry for x and y and its rotation entry
  // for theta: where the scene leaves a direction unconstrained (a featureless corridor) the pose
  // stays where it started along it.
  double damping = 0.001;
  double converged_translation = 1e-5;  // metres
  double converged_rotation = 1e-6;     // radians
  // A return agrees with the map when the line of its nearest lined map point within twice this is
  // within this, or else a map point facing the same way is.
  double inlier_distance = 0.05;  // metres
  // The standard deviation of one return's point-to-line distance (metres), when a prior is given.
  // Returns of one scan are not independent (one wall, one range bias), so this is larger than the
  // sensor's noise: it sets how much the many returns outweigh the prior.
  double point_sigma = 0.1;
  void validate() const;  // throws InvalidArgument
};

struct PointMatchResult {
  Pose2 T_map_scan;                  // the scan's frame in the map's frame
  std::size_t correspondences = 0;   // returns paired with the map in the last iteration
  std::size_t inliers = 0;           // returns that agree (inlier_distance)
  double inlier_fraction = 0.0;      // inliers / returns of the scan
  double rms = 0.0;                  // metres: rms point-to-line distance of the inliers
  // Sum of J^T J over the inliers in the last iteration, for a left perturbation of T_map_scan
  // (map-frame translation, then rotation): its smallest eigenvalue says how well the scene fixes
  // the pose (a corridor fixes one direction only).
  Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();
  bool ok = false;  // false when too few correspondences (T0 returned)
};

// A Gaussian prior on T_map_scan (e.g. odometry): it decides only the directions the returns leave
// open (along a featureless corridor), since the returns' information dwarfs it elsewhere.
struct PosePrior {
  Pose2 T_map_scan;
  double sigma_translation = 0.1;  // metres, per axis
  double sigma_rotation = 0.1;     // radians
};

// Registers `scan` (its own frame) onto `map`, starting from T0 = T_map_scan. The point-to-line
// residuals count in units of `point_sigma` against the prior's sigmas.
PointMatchResult matchScanToMap(const PointMap& map, const ScanPoints& scan, const Pose2& T0,
                                const PointMatchOptions& options = {},
                                const std::optional<PosePrior>& prior = std::nullopt);

// Exhaustive search for a scan's pose on the map's points (correlative scan matching, E. Olson, "Real-
// time correlative scan matching", ICRA 2009), for when there is no prior to start a refinement from:
// a step without odometry may move metres and turn far on the spot, beyond the reach of a refinement
// and often of the corner matcher, while a window search holds the truth in nearly every case. The
// map's points are blurred into a likelihood grid; every heading on a regular step and every
// translation on the grid's cells is scored by the summed likelihood of the scan's returns. The best
// few distinct poses come out, to be refined (matchScanToMap) and judged by the caller.
struct PoseSearchOptions {
  double window_translation = 3.5;    // metres: half-extent on x and y around the centre
  double window_rotation = 3.14159265358979;  // radians: half-extent around the centre's heading
  double resolution = 0.1;            // metres: grid cell and translation step
  double rotation_step = 0.0349065850;  // radians (2 degrees)
  // Each map point spreads exp(-d^2 / (2 sigma^2)) over the cells within 3 sigma (the maximum where
  // points overlap): wide enough that a pose half a step off in translation and rotation still scores.
  double sigma = 0.15;                // metres
  std::size_t max_points = 90;        // returns scored, evenly subsampled
  std::size_t per_rotation = 3;       // best translations kept per heading (apart by nms_translation)
  std::size_t candidates = 10;        // distinct poses returned
  double nms_translation = 0.4;       // metres: poses closer than this and ...
  double nms_rotation = 0.1;          // ... this (radians) to a better one are the same
  std::size_t max_cells = 20000000;   // likelihood grid bound (InvalidArgument beyond)
  void validate() const;              // throws InvalidArgument
};

struct PoseCandidate {
  Pose2 T_map_scan;
  double score = 0.0;  // mean likelihood of the scored returns, in [0, 1]
};

// The best distinct poses of `scan` on `map` within the window around `centre` (T_map_scan), best
// first (ties: lower heading, then row, then column). Empty when the map or the scan has no point.
// Deterministic.
std::vector<PoseCandidate> searchScanOnMap(const PointMap& map, const ScanPoints& scan, const Pose2& centre,
                                           const PoseSearchOptions& options = {});

// Counts the returns of `scan`, moved by T_map_scan, that agree with the map (see PointMatchOptions).
std::size_t pointMapInliers(const PointMap& map, const ScanPoints& scan, const Pose2& T_map_scan,
                            double inlier_distance);

// What the returns that agree with the map (as pointMapInliers counts them) say about the pose, per
// return and unit of distance, for a left perturbation of T_map_scan: a return on a line fixes the
// pose along the line's normal only (PointMatchResult::hessian holds those alone), and so does one
// whose scan neighbours (within 1 m) lie on a line through it (or its one neighbour within 1 m); one that agrees with a map point that
// has no line and has no such neighbours (a post's edge, a leg, clutter) fixes it in both directions. Its eigen-directions with small eigenvalues are the ones the scene
// leaves open (along a featureless corridor), whatever fixes the others.
Eigen::Matrix3d pointMapInformation(const PointMap& map, const ScanPoints& scan, const Pose2& T_map_scan,
                                    double inlier_distance);

}  // namespace selfloc
