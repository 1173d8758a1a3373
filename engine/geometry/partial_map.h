#pragma once
// Partial maps: the paper's sensor-independent map representation (section 4: "the devised
// localization method is actually independent from the sensor ... provided that they are sets of
// segments").
#include <vector>

#include "engine/geometry/free_space.h"
#include "engine/geometry/segment.h"

namespace selfloc {

// A partial map: the directed segments one robot saw from one place (or several places, already
// placed), in the frame of `origin`'s robot. Segments keep the order they were extracted in (scan order
// for a laser), which the "successive segments" generator relies on.
struct PartialMap {
  std::vector<Segment> segments;
  Pose2 origin;          // pose of the map frame in the world, when known (reference or estimate)
  double stamp = 0.0;    // seconds
  FreeSpace free_space;  // what the sensor saw empty (may be empty: then no free-space evidence)

  double totalLength() const {
    double s = 0;
    for (const auto& seg : segments) s += seg.length();
    return s;
  }
};

}  // namespace selfloc
