#pragma once
// A likelihood field over a segment map: for every cell, how close the nearest wall is and which way
// it faces. A pose is scored by sampling the partial map's segments and looking each sample up: one
// array read per sample, against the whole map, whatever its size. The localizer uses it to rank
// thousands of voted poses before the costlier segment-pair re-vote of eq. 12 on the best few.
#include <cstdint>
#include <vector>

#include "engine/geometry/free_space.h"
#include "engine/geometry/pose2.h"
#include "engine/geometry/segment.h"

namespace selfloc {

struct LikelihoodFieldOptions {
  double cell = 0.05;          // metres
  double sigma = 0.1;          // metres: a sample at distance d scores exp(-d^2 / (2 sigma^2)) ...
  double max_distance = 0.3;   // ... and nothing beyond this
  // ... when the sample's segment and the nearest map segment face the same way within this
  // (radians): a wall seen from its other side is not the same wall.
  double max_angle = 0.5235987756;  // 30 degrees
  void validate() const;
};

// Points sampled along segments, each with its segment's direction.
struct DirectedSamples {
  std::vector<Vec2> points;
  std::vector<Vec2> directions;  // unit vectors
  std::size_t size() const { return points.size(); }
};
// Samples every `step` metres along each segment (at least its midpoint).
DirectedSamples sampleSegments(const std::vector<Segment>& segments, double step);

class LikelihoodField {
 public:
  explicit LikelihoodField(const std::vector<Segment>& map, const LikelihoodFieldOptions& options = {});
  // Sum over the samples moved by T of their likelihood: in [0, samples.size()].
  double score(const DirectedSamples& samples, const Pose2& T) const;
  // The negative evidence: the fraction of the free space's rays (every `stride`-th with a return),
  // moved by T, that pass through a wall of the map more than `margin` metres before their return
  // and after leaving the sensor. Two places whose walls explain the partial map equally well
  // differ in what the sensor saw through.
  double rayConflict(const FreeSpace& free, const Pose2& T, double margin, std::size_t stride) const;
  const LikelihoodFieldOptions& options() const { return options_; }

 private:
  LikelihoodFieldOptions options_;
  Vec2 origin_ = Vec2::Zero();
  long width_ = 0, height_ = 0;
  std::vector<float> distance_;   // to the nearest segment; max_distance when none is nearer
  std::vector<float> ux_, uy_;     // unit direction of that segment
  std::vector<std::uint8_t> wall_; // a segment passes within half a cell diagonal of the centre
  double cos_max_angle_ = 0.0;
};

}  // namespace selfloc
