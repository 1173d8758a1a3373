#pragma once
// CAMERA.md section 2's acceptance of `omni edges`, as a function: reported edges matched one-to-one,
// nearest first, to true visible edges within 1.5 deg of azimuth; recall and azimuth error over the
// eligible true edges, precision over the reported ones, distance error over matched edges whose floor
// contact is imaged within 2 m (a null distance counts as a miss).
#include <vector>

#include "sensors/omni/radial_edges.h"
#include "sensors/sim/omni_render.h"

namespace selfloc::omni {

// One reported edge matched to a true edge (indices into the two lists of one frame).
struct EdgeMatch {
  int reported = -1, truth = -1;
  double azimuth_error_rad = 0.0;
};

struct EdgeScore {
  int reported = 0, matched = 0;        // matched: reported edges matched to any visible true edge
  int eligible = 0, eligible_found = 0;
  std::vector<double> azimuth_errors_deg;    // |error| of each matched eligible edge
  std::vector<double> distance_rel_errors;   // |error| / distance of matched edges with contact <= 2 m;
                                             // a null distance enters as +inf
  std::vector<double> eligible_distance_rel_errors;  // the same over eligible true edges only
  std::vector<EdgeMatch> matches;            // of the last scoreEdges call (add() does not merge them)
  void add(const EdgeScore& other);
  double recall() const { return eligible ? double(eligible_found) / eligible : 1.0; }
  double precision() const { return reported ? double(matched) / reported : 1.0; }
  double medianAzimuthErrorDeg() const;      // NaN when empty
  double medianDistanceRelError() const;     // NaN when empty
  double medianEligibleDistanceRelError() const;
};

EdgeScore scoreEdges(const std::vector<RadialEdge>& reported, const std::vector<sim::OmniEdgeTruth>& truth);

}  // namespace selfloc::omni
