#pragma once
// `selfloc omni tracks DIR --out tracks.png` (paper Figure 10: the azimuth of every tracked edge against
// time) and `selfloc omni localize DIR --json OUT` (CAMERA.md section 2): the drive directory's frames
// through the radial-edge detector, the edge tracker and the pose EKF.
#include <functional>
#include <string>
#include <vector>

#include "sensors/omni/drive_dir.h"
#include "sensors/omni/edge_tracker.h"
#include "sensors/omni/omni_localizer.h"

namespace selfloc::cli {

// The edges of frame k of a drive (the detector on frames/NNNNNN.png, or anything else in tests), and
// the milliseconds the detection took.
using EdgeSource = std::function<std::vector<omni::EdgeObservation>(std::size_t frame, double& detect_ms)>;

struct OmniLocalizeRun {
  std::vector<double> t;
  std::vector<Pose2> poses;             // map frame, one per frame
  std::vector<omni::OmniFrameResult> frames;
  double detect_ms_per_frame = 0.0;     // edge detection
  double track_ms_per_frame = 0.0;      // tracking, association and the EKF
};

// Runs the localizer over every frame of `drive`; progress on stderr when `progress`.
OmniLocalizeRun localizeDrive(const omni::DriveDir& drive, const EdgeSource& edges,
                              const omni::OmniLocalizerOptions& options, bool progress);

// The JSON of `omni localize`: {"poses": [[t, x, y, theta], ...], "ms_per_frame": ..., ...}.
std::string localizeJson(const OmniLocalizeRun& run);

// Tracks of a whole drive (confirmed ones, dead or alive at the end), for Figure 10.
std::vector<omni::EdgeTrack> trackDrive(const omni::DriveDir& drive, const EdgeSource& edges,
                                        const omni::EdgeTrackerOptions& options, bool progress);
// Figure 10 as an 8-bit BGR PNG: azimuth (deg) up, time (s) right, one colour per track.
std::vector<unsigned char> drawTracksPng(const std::vector<omni::EdgeTrack>& tracks, double t0, double t1,
                                         int width, int height);

// The commands, registered in the `omni` group through registerOmniLocalizeCommands
// (robot/cli/omni_command.h); also on their own, argv[0] being the subcommand's word ("tracks",
// "localize").
int runOmniTracks(int argc, char** argv);
int runOmniLocalize(int argc, char** argv);

}  // namespace selfloc::cli
