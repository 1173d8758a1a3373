#pragma once
// The knobs of the live localization service (`selfloc serve`, issue 17), in one place: the map the
// server loads, how a session tracks and relocalizes a robot, and the server's limits.
#include <cstddef>
#include <string>

#include "engine/points/point_map.h"
#include "engine/grid/vectorize.h"
#include "engine/localization/voting_localizer.h"
#include "sensors/laser/segment_extraction.h"

namespace selfloc::service {

struct ServiceMapOptions {
  // A segment map (or the segments vectorized from a map_server grid, when the grid gives no wall
  // cell) becomes wall points every this many metres, each seen from its segment's left side.
  double segment_point_step_m = 0.03;
  PointMapOptions point_map;  // the tracking map: lines fitted through the wall points
  VectorizeOptions vectorize;  // map_server grid -> wall segments for the voting localizer
  LocalizerOptions localizer;  // threads: `selfloc serve` sets ServerOptions::relocalize_threads
  void validate() const;       // throws InvalidArgument
};

struct TrackerOptions {
  // Tracking: the odometry increment moves the last pose (the prior), and the scan's returns are
  // registered point-to-line on the map's walls (engine/point_map.h). The frame is TRACKED when at
  // least `min_inliers` of its returns agree with the map and the refinement moved the prior by at
  // most max_correction_m / max_correction_rad (odometry drifts by centimetres between frames; a
  // larger correction is a jump into another basin).
  PointMatchOptions match;
  double min_inliers = 0.5;
  double max_correction_m = 0.5;
  double max_correction_rad = 0.35;  // 20 degrees
  double odometry_sigma_m = 0.1;     // the prior's standard deviation per frame (metres)
  double odometry_sigma_rad = 0.0872664626;  // 5 degrees
  // Frames in a row that fail to track before the session relocalizes (the frames in between are
  // answered LOST with the odometry prediction).
  std::size_t lost_after = 1;
  // Relocalization (paper section 2.4): the voting localizer's best `relocalize_candidates` answers
  // are each refined on the wall points and scored by the fraction of returns that agree less
  // relocalize_conflict_per_m for every metre of map wall lying deeper than
  // relocalize_conflict_margin_m inside the space the scan saw free; the best wins when at least
  // `relocalize_min_inliers` of the returns agree with it.
  std::size_t relocalize_candidates = 8;
  double relocalize_min_inliers = 0.6;
  double relocalize_conflict_per_m = 0.05;
  double relocalize_conflict_margin_m = 0.3;
  // One scan is often ambiguous (intel's first scan fits a corridor turned half round better than the
  // truth). A relocalization takes the last `relocalize_scans` frames since the track was lost (or
  // since the start), placed by their odometry, as one partial map, and is accepted when its
  // confidence (1 - the best distinct runner-up's score / the winner's) is at least
  // `relocalize_min_confidence`, or when that many frames have been tried; until then the frames are
  // answered LOST. Fewer than `relocalize_min_scans` frames (with odometry) are not tried at all: on
  // intel two scans turning on the spot were placed 20 m off with a confident score, three are right.
  std::size_t relocalize_scans = 5;
  std::size_t relocalize_min_scans = 3;
  double relocalize_min_confidence = 0.1;
  laser::SegmentExtractionOptions extraction;
  void validate() const;  // throws InvalidArgument
};

struct ServerOptions {
  std::string listen = "127.0.0.1:50051";
  // Frames tracked at once (0: all cores).
  int threads = 0;
  // Relocalizations (tens of milliseconds each) run on their own threads at a lower OS priority, so
  // that a robot being relocalized never holds up the tracking of the others (a millisecond a frame).
  int relocalize_threads = 1;
  // true: a stream's relocalization runs in the background; the frame that needs it and those that
  // come meanwhile are answered LOST at once, and the first frame tracked from its result says
  // RELOCALIZED. No robot's frames wait behind a relocalization (tens of milliseconds), which with
  // many robots starting at once is what sets the latency percentiles. false: the frame waits for
  // its relocalization (every frame's answer is as good as it can be; replays as fast as possible).
  bool relocalize_async = true;
  // With relocalize_async: a frame still waits for its relocalization when no other relocalization
  // is queued or running, since then waiting holds up no other robot; a robot that starts alone gets
  // its fix on its third frame rather than a frame or two later.
  bool relocalize_wait_when_idle = true;
  // A frame larger than this (bytes on the wire) or with more rays is answered INVALID_ARGUMENT and
  // the stream stays up. gRPC itself refuses messages above max_receive_bytes (the stream ends with
  // RESOURCE_EXHAUSTED; other streams and the server are not affected).
  std::size_t max_frame_bytes = 1 << 20;
  std::size_t max_rays = 16384;
  std::size_t max_receive_bytes = 4 << 20;
  // On SIGINT / SIGTERM (or shutdown()): frames being computed are answered, idle streams are ended
  // with UNAVAILABLE at once, and whatever is left after this many seconds is cancelled.
  double shutdown_grace_s = 5.0;
  TrackerOptions tracker;
  ServiceMapOptions map;
  void validate() const;  // throws InvalidArgument
};

}  // namespace selfloc::service
