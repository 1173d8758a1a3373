#pragma once
// Laser scan -> partial map (paper section 4: "the points acquired from a scan are transformed in a set
// of lines called partial map"). Split-and-merge over the ordered valid points with a least-squares
// refit, breaking at range discontinuities and invalid rays. Segments come out in scan order, which the
// "successive segments" transformation generator relies on.
//
// Pipeline (segment_extraction.cpp): runs of consecutive valid rays -> iterative split at the point
// farthest from the chord -> the boundary between two neighbouring pieces moved to where the two
// orthogonal-regression lines fit best (small pieces between them absorbed) -> merge of neighbours that
// are one line -> end points that are outliers of their own line dropped (mixed returns at depth edges)
// -> final fit, filters -> end points of neighbours that meet at a corner moved onto the intersection of
// their lines.
#include <cstddef>
#include <vector>

#include "engine/geometry/partial_map.h"
#include "engine/geometry/segment.h"
#include "sensors/laser/scan.h"

namespace selfloc::laser {

struct SegmentExtractionOptions {
  // Split a run when a point lies farther than this from the chord (metres) ...
  double split_distance = 0.05;
  // ... plus this many metres per metre of the point's range (far points are noisier).
  double split_distance_per_metre = 0.005;
  // Break a run between consecutive valid rays whose end points are farther apart than
  // max(break_distance, break_distance_factor * r * |angle_increment|) (metres), r the smaller of the
  // two ranges. Point spacing on a wall is r * angle_increment / cos(incidence), so factor 10 keeps a
  // wall seen up to ~84 degrees off its normal in one run; a smaller factor cuts corridor walls at
  // grazing angles into pieces, and the jumps it no longer breaks at are still split off by the split
  // step.
  double break_distance = 0.25;
  double break_distance_factor = 10.0;
  // Merge neighbouring segments when their joint least-squares line fits all points within
  // split_distance (plus the per-metre term) and their direction differs less than this (radians).
  double merge_angle = 0.0872664626;  // 5 degrees
  // Short segments are noisy, but the corners they form are most of the landmarks in cluttered rooms,
  // so the minimum is small.
  std::size_t min_points = 3;         // a segment needs at least this many points
  double min_length = 0.15;           // metres
  // An end point of a segment farther than max(end_outlier_distance, 3 * rms of the other points) from
  // the line through the other points is dropped (metres; up to 2 points per end). This removes mixed
  // returns at depth discontinuities that are too close to the line to be split off. 0 disables it.
  double end_outlier_distance = 0.03;
  // Neighbouring segments of one run (at most 4 dropped points between them) get their facing end
  // points moved onto the crossing of their lines when the crossing lies within one point spacing (the
  // distance from the end point to its neighbour on the same segment) plus corner_snap_distance of each
  // end point: the true corner lies between the last ray on one wall and the first on the other, so
  // this puts segment ends on the corner rather than up to a ray spacing short of it, while an
  // occlusion edge inside a run (its crossing lies farther out) keeps its ends (metres; negative
  // disables snapping).
  double corner_snap_distance = 0.08;

  // Throws InvalidArgument naming the first option outside its domain (negative distances, a NaN, a
  // merge angle outside [0, pi/2]).
  void validate() const;
};

// One extracted segment with the rays it was fitted to (first, last inclusive) and its fit quality.
struct ScanSegment {
  Segment segment;                 // end points: first and last points projected onto the fitted line
                                   // (or the corner with the neighbouring segment, see corner_snap_distance)
  std::size_t first_ray = 0, last_ray = 0;
  std::size_t points = 0;          // valid rays fitted (rays between first and last may have been dropped)
  double rms = 0.0;                // metres, RMS perpendicular distance of its points to the line
};

// Segments of one scan in the robot frame (laser offset applied), in scan order (first_ray increasing,
// no two segments sharing a ray). Validates the options (InvalidArgument). Rays with non-finite ranges are
// invalid and never crash it.
std::vector<ScanSegment> extractScanSegments(const LaserScan& scan,
                                             const SegmentExtractionOptions& options = {});

// The partial map of one scan: its segments in scan order, its free space (the valid rays), stamp
// from the scan, origin identity.
PartialMap extractPartialMap(const LaserScan& scan, const SegmentExtractionOptions& options = {});

}  // namespace selfloc::laser
