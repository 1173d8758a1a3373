#pragma once
// CALIB.yaml (CAMERA.md section 1) with yaml-cpp, and the calibration's POSES.txt.
//   image_width: 768
//   image_height: 576
//   M: [m1, ..., m12]                          # row-major 3 x 4, eq. 4
//   T: {alpha_rad: 0.0, dx_m: 0.0, dy_m: 0.0}  # eq. 5
// Readers ignore keys they do not know.
#include <string>
#include <vector>

#include "engine/pose2.h"
#include "engine/vision/floor_projection.h"

namespace selfloc::floorcam {

// Parses CALIB.yaml text; a missing or non-numeric key is a ParseError naming the key (and `name`).
// M is rescaled so that m12 = 1 when it is given with another positive m12; the result is validated
// (FloorCalibration::validate, reported as a ParseError).
vision::FloorCalibration parseCalibrationYaml(const std::string& text, const std::string& name);
// Reads the file; IoError when it cannot be opened.
vision::FloorCalibration readCalibrationYaml(const std::string& path);
// The text of CALIB.yaml, numbers in shortest round-trip form. `comment` lines (without '#') go first.
std::string formatCalibrationYaml(const vision::FloorCalibration& c, const std::vector<std::string>& comment = {});

// One line of POSES.txt: `image_name x y theta`.
struct PoseLine {
  std::string image_name;
  Pose2 pose;
  std::size_t line = 0;  // 1-based, for messages
};
// Blank lines and lines starting with '#' are skipped. A malformed line, a non-finite number or a
// repeated image name is a ParseError naming the file and line.
std::vector<PoseLine> parsePosesText(const std::string& text, const std::string& name);
std::vector<PoseLine> readPosesFile(const std::string& path);
std::string formatPosesText(const std::vector<PoseLine>& poses, const std::string& header_comment = "");

}  // namespace selfloc::floorcam
