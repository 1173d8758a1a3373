#pragma once
// Map outputs of a vote grid: the ROS map_server pair (YAML + PGM, loadable by nav2 and ROS 1) and a
// PNG picture with the robot's trajectory drawn over it; and the map_server pair read back as an
// occupancy grid (any map_server map, not only ours). Every file is written to PATH.tmp and renamed
// (writeFileAtomically), so an interrupted run never leaves a half-written map.
#include <string>
#include <vector>

#include "engine/grid/occupancy_grid.h"
#include "engine/geometry/pose2.h"
#include "engine/grid/vote_grid.h"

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

// Reads a ROS map_server map: the YAML at `yaml_path` and the PGM image it names (relative to the
// YAML's directory unless absolute). What the YAML must hold, as map_server requires it:
//   image, resolution (> 0), origin [x, y, yaw] (yaw must be 0: a rotated map is refused),
//   negate (0 / 1 / true / false), occupied_thresh and free_thresh (in [0, 1]);
// and may hold mode (trinary, the default, or scale; raw is refused). Other keys are ignored, as
// map_server ignores them; a key given twice is refused. The YAML is parsed by yaml-cpp (flow or block
// sequences, quotes, comments, document markers), the PGM by the reader here (see map_io.cpp for why
// not OpenCV's). The image must be a PGM: P5 (binary, 8- or 16-bit samples) or P2 (ASCII),
// with '#' comments in the header and maxval 1 .. 65535. Each pixel is classified as map_server
// does: p = (maxval - value) / maxval (value / maxval when negate), Obstacle when p > occupied_thresh,
// Free when p < free_thresh, Unknown otherwise. In scale mode map_server gives the pixels in between
// an occupancy from 1 to 99; a three-state grid has no such value, so they are Unknown too, and the
// two modes read the same (a PGM has no alpha channel, the other difference). PGM row 0 is the top
// (largest y): it becomes the grid's last row, and the origin is the lower-left corner of the bottom
// row's first pixel. Reads back exactly what writeMapServer writes.
// Throws ParseError for every bad input: naming the YAML and the line for a bad or missing value
// (line 0 for a missing key or a file that cannot be read), the image file for a bad image (not a PGM,
// width or height 0 or over 2^28 cells, bad maxval, a sample above maxval, truncated pixel data).
OccupancyGrid readMapServer(const std::string& yaml_path);

// Writes an RGB PNG of the grid, `scale` pixels per cell side (1 .. 64): free cells light, obstacles
// dark, unknown grey; the trajectory (world poses) as a blue polyline over it, its start marked by a
// green square and its end by a red one. The picture covers the grid's bounds, widened to hold the
// whole trajectory. Throws InvalidArgument on a bad scale or a picture over 2^28 pixels, IoError when
// the file cannot be written.
void writeMapPng(const VoteGrid& grid, const std::vector<Pose2>& trajectory, const std::string& path,
                 int scale = 1);

}  // namespace selfloc
