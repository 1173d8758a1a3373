#pragma once
// Re-localization of the omnidirectional sensor in the map of vertical edges without a prior: the data
// association search of sensors/omni/omni_localizer.h done over the whole map instead of inside the
// pose filter's gates. Used when the pose filter is lost (its innovations stay inconsistent over several
// frames, for example after the robot was carried somewhere: the "kidnapped robot").
//
// Hypotheses come from pairs of detected edges with a floor-contact distance: each is a point in the
// robot frame, and a pair of map edges as far apart as the two points fixes the pose (a rigid 2D
// transform from two point correspondences). Every hypothesis is scored by the detections it explains
// (the bearing of some map edge within the gate, and its distance where measured); the best are refined
// by Gauss-Newton on their inliers' bearings and distances and scored again. The answer is the best
// hypothesis if it explains enough detections and clearly more than any distinct pose.
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "engine/geometry/pose2.h"
#include "sensors/omni/edge_tracker.h"

namespace selfloc::omni {

struct RelocalizationOptions {
  double bearing_sigma_rad = 0.0122;      // a detection's azimuth noise (the localizer's bearing sigma)
  double distance_sigma_floor_m = 0.01;   // sigma(D) = floor + rel D + quad D^2, as in the localizer
  double distance_sigma_rel = 0.02;
  double distance_sigma_quad_per_m = 0.01;
  double gate_sigmas = 3.0;               // a detection is explained within this many sigmas
  double ambiguity_margin = 4.0;          // a match refines the pose only when every other map edge's
                                          // normalized squared distance exceeds its own by this
  double min_pair_separation_m = 0.25;    // two points closer than this fix the heading too poorly
  double min_range_m = 0.15;              // map edges considered lie within these distances of a
  double max_range_m = 8.0;               // hypothesis
  int min_inliers = 5;                    // detections the answer must explain ...
  int min_distance_inliers = 2;           // ... of which this many with a matching distance
  double min_inlier_share = 0.5;          // ... and at least this share of the detections with a distance
  double min_score_margin = 2.0;          // the best must beat every distinct pose by this score
  double distinct_position_m = 0.3;       // poses further apart than this (or turned more than
  double distinct_heading_rad = 0.17;     // this) are distinct hypotheses
  int refine_best = 24;                   // hypotheses refined after the first scoring
  void validate() const;                  // InvalidArgument naming the field
};

struct RelocalizationResult {
  Pose2 pose;                             // map frame
  Eigen::Matrix3d cov = Eigen::Matrix3d::Identity();  // of the refined pose (Gauss-Newton)
  double score = 0.0;                     // explained detections; one with a matching distance counts 2
  int inliers = 0, distance_inliers = 0;
  double runner_up_score = 0.0;           // the best distinct pose's score
  std::size_t hypotheses = 0;             // pose hypotheses generated
};

// The pose of the robot in the map from one frame's detections, or nullopt when they do not determine
// it (too few distances, or an ambiguity). `landmarks` as OmniLocalizer takes them.
std::optional<RelocalizationResult> relocalize(const std::vector<Vec2>& landmarks,
                                               const std::vector<EdgeObservation>& detections,
                                               const RelocalizationOptions& options = {});

}  // namespace selfloc::omni
