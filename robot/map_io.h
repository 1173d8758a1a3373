#pragma once
// Map outputs of a vote grid: the ROS map_server pair (YAML + PGM, loadable by nav2 and ROS 1) and a
// PNG picture with the robot's trajectory drawn over it. Every file is written to PATH.tmp and renamed
// (writeFileAtomically), so an interrupted run never leaves a half-written map.
#include <string>
#include <vector>

#include "engine/pose2.h"
#include "engine/vote_grid.h"

namespace selfloc {

// Writes the grid as a map_server map: `pgm_path` gets an 8-bit binary PGM (P5), one pixel per cell,
// row 0 at the top (largest y), free = 254, obstacle = 0, unknown = 205; `yaml_path` gets
//   image: <pgm>            (as given when relative: map_server resolves it against the YAML's
//                            directory, and so does this function; an absolute path in the YAML's
//                            directory is written as its file name, elsewhere as the absolute path)
//   mode: trinary
//   resolution: <metres per cell>
//   origin: [x, y, 0.0]     (world coordinates of the lower-left corner of the lower-left pixel)
//   negate: 0
//   occupied_thresh: 0.65
//   free_thresh: 0.196
// free_thresh is 0.196, not nav2's 0.25 default: map_server reads a pixel as free when
// (255 - value) / 255 < free_thresh, and (255 - 205) / 255 = 0.1961 would make every unknown cell free
// (the bug fixed in navigation2 PR #5278, which pins trinary maps to 0.65 / 0.196 as ROS 1 did).
// An empty grid is written as one unknown cell at the origin. The PGM is written before the YAML, so
// a YAML never names a missing image. Throws IoError when a file cannot be written.
void writeMapServer(const VoteGrid& grid, const std::string& yaml_path, const std::string& pgm_path);

// Writes an RGB PNG of the grid, `scale` pixels per cell side (1 .. 64): free cells light, obstacles
// dark, unknown grey; the trajectory (world poses) as a blue polyline over it, its start marked by a
// green square and its end by a red one. The picture covers the grid's bounds, widened to hold the
// whole trajectory. Throws InvalidArgument on a bad scale or a picture over 2^28 pixels, IoError when
// the file cannot be written.
void writeMapPng(const VoteGrid& grid, const std::vector<Pose2>& trajectory, const std::string& path,
                 int scale = 1);

}  // namespace selfloc
