#pragma once
// The drive directory of `omni localize` (shared/CAMERA.md section 2):
//   DIR/mirror.yaml           the sensor
//   DIR/frames/NNNNNN.png     frames numbered from 000000, consecutive
//   DIR/odometry.txt          one `t x y theta` per frame: the dead-reckoned pose in the odometry frame
//   DIR/landmarks.txt         `x y` per line: every vertical edge of the map (no ids, no order)
//   DIR/initial_pose.txt      `x y theta`: the map pose at the first frame
// In the text files blank lines and everything after a `#` are ignored.
#include <string>
#include <vector>

#include "engine/geometry/pose2.h"

namespace selfloc::omni {

struct OdometryRecord {
  double t = 0.0;  // s
  Pose2 pose;      // odometry frame
};

struct DriveDir {
  std::string dir;
  std::string mirror_path;          // DIR/mirror.yaml (read by the mirror model, not here)
  std::vector<std::string> frames;  // DIR/frames/000000.png, ... in order
  std::vector<OdometryRecord> odometry;  // one per frame
  std::vector<Vec2> landmarks;
  Pose2 initial_pose;
};

// Reads and checks a drive directory. Errors: IoError for a directory or file that is missing or
// unreadable (an empty directory says what it should hold); ParseError naming the file and the line for
// a malformed line, no landmarks, no initial pose, times going backwards, or an odometry file whose
// line count differs from the frame count; a gap in the frame numbers names the missing frame.
DriveDir readDriveDir(const std::string& dir);

// The three text files alone (ParseError naming `path` and the line; IoError when unreadable).
std::vector<OdometryRecord> readOdometryFile(const std::string& path);
std::vector<Vec2> readLandmarksFile(const std::string& path);
Pose2 readInitialPoseFile(const std::string& path);

// Parsers of the same formats from text, `name` standing for the file in errors.
std::vector<OdometryRecord> parseOdometry(const std::string& text, const std::string& name);
std::vector<Vec2> parseLandmarks(const std::string& text, const std::string& name);
Pose2 parseInitialPose(const std::string& text, const std::string& name);

}  // namespace selfloc::omni
