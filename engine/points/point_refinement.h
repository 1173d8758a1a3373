#pragma once
// Point-to-line refinement on the raw returns behind two partial maps (their FreeSpace ranges are the
// scan points; point to point for a return with no line through it). Segments drop clutter shorter than the extraction's minimum; in a corridor that clutter
// (door frames, pipes, furniture legs) is what fixes the position along the walls, so the final pose is
// polished on every point, after the segment machinery has found the right basin.
#include <cmath>
#include <cstdint>
#include <vector>

#include "engine/geometry/free_space.h"

namespace selfloc {

struct PointRefineOptions {
  int iterations = 20;
  // Correspondence gate (metres), shrinking linearly from the first to the last value over the
  // iterations: wide enough to pull in a pose a few decimetres off, tight at the end.
  double max_distance_start = 0.4;
  double max_distance_end = 0.1;
  // > 0: the gate is not shrunk linearly but held at max_distance_start, then this, then
  // max_distance_end, for a third of the iterations each; a stage ends early once a step moves less
  // than `stage_converged` metres (and a tenth of that in radians). Along a corridor only a few
  // clutter returns pin the position and the pose moves towards them over many steps, which a gate
  // shrinking under it cuts short.
  double max_distance_mid = 0.0;
  double stage_converged = 1e-4;
  // > 0: Huber weights on the residuals, quadratic up to this (metres) and linear beyond. Least
  // squares lets the returns a wide gate pairs with the wrong wall or clutter (up to the gate away)
  // outweigh the few that fix the position along a corridor, and slide the pose along it.
  double huber_scale = 0.0;
  // A point's normal comes from its neighbours in scan order when they lie within this (metres).
  double normal_neighbour_distance = 0.25;
  void validate() const;
};

// The points of a FreeSpace (map frame) with their normals and a dense grid over their bounding box
// (cells in CSR form) for nearest-point look-ups. Built once per map and reused by every refinement
// and inlier count on it.
class PointSet {
 public:
  PointSet(const FreeSpace& free, double normal_neighbour_distance, double cell);
  std::size_t size() const { return p_.size(); }
  const std::vector<Vec2>& points() const { return p_; }
  const Vec2& normal(std::size_t k) const { return n_[k]; }  // zero when undefined
  const Vec2& sensor() const { return sensor_; }  // the sensor's position, in the same frame
  // Index of the nearest point within `gate` (gate <= the constructor's cell), or -1; ties go to
  // the lower index.
  long nearest(const Vec2& q, double gate) const;

 private:
  std::vector<Vec2> p_, n_;
  Vec2 sensor_ = Vec2::Zero();
  double cell_;  // of the grid: half the constructor's cell
  double x0_ = 0, y0_ = 0;
  long nx_ = 0, ny_ = 0;
  std::vector<std::uint32_t> start_;  // cell -> [start_[c], start_[c+1]) in items_
  std::vector<std::uint32_t> items_;  // point indices, ascending within a cell
  std::vector<Vec2> cell_points_;     // p_[items_[i]]: a cell's points side by side for the look-ups
};

struct PointRefineResult {
  Pose2 T_1_2;
  std::size_t correspondences = 0;  // in the last iteration
  bool ok = false;                  // false when degenerate or too few points (T0 returned)
};

// Refines T_1_2 so that the points of `b`, moved by it, lie on the local lines through the points of
// `a` (Gauss-Newton on the point-to-line distances, each correspondence the nearest point of a).
// `a` must have been built with a cell of at least options.max_distance_start.
PointRefineResult refineOnPoints(const PointSet& a, const PointSet& b, const Pose2& T0,
                                 const PointRefineOptions& options = {});

// How many points of `b`, moved by T_1_2, have a point of `a` within `distance` (<= a's cell).
std::size_t pointInliers(const PointSet& a, const PointSet& b, const Pose2& T_1_2, double distance);

// How many points of `b`, moved by T_1_2, lie on the surface `a` saw there: the nearest point of `a`
// within `gate` (<= a's cell) was seen from the same side (the directions from the two points back
// to their sensors make an acute angle), and the moved point is within `distance` of the line
// through it (of the point itself where it has none). pointInliers asks for a point of `a` within
// `distance`: where a wall's returns lie more than twice that apart (yet close enough to have
// lines), it counts best the moves that lay b's samples on a's, in a corridor often the one that
// puts b's sensor where a's was, since both sample their walls alike from where they stand. And a
// wall seen from its other side is not the same surface.
std::size_t surfaceInliers(const PointSet& a, const PointSet& b, const Pose2& T_1_2, double gate,
                           double distance);

}  // namespace selfloc
