#include "sensors/omni/drive_dir.h"

#include <cerrno>
#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "engine/error.h"

namespace selfloc::omni {

namespace fs = std::filesystem;

namespace {

std::string readText(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw IoError("cannot read " + path + ": no such file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot read " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw IoError("cannot read " + path);
  return ss.str();
}

// The numbers of each content line (comments and blanks dropped) with its 1-based line number;
// every line must hold exactly `n` finite numbers.
std::vector<std::pair<std::size_t, std::vector<double>>> numberLines(const std::string& text, const std::string& name,
                                                                     std::size_t n, const char* layout) {
  std::vector<std::pair<std::size_t, std::vector<double>>> out;
  std::istringstream in(text);
  std::string line;
  for (std::size_t no = 1; std::getline(in, line); ++no) {
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream words(line);
    std::vector<double> v;
    std::string w;
    while (words >> w) {
      char* end = nullptr;
      errno = 0;
      const double d = std::strtod(w.c_str(), &end);
      if (end == w.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(d))
        throw ParseError(name, no, "'" + w + "' is not a finite number (expected '" + layout + "')");
      v.push_back(d);
    }
    if (v.empty()) continue;
    if (v.size() != n)
      throw ParseError(name, no, "expected " + std::to_string(n) + " numbers '" + layout + "', got " +
                                     std::to_string(v.size()));
    out.push_back({no, std::move(v)});
  }
  return out;
}

}  // namespace

std::vector<OdometryRecord> parseOdometry(const std::string& text, const std::string& name) {
  std::vector<OdometryRecord> out;
  for (const auto& [no, v] : numberLines(text, name, 4, "t x y theta")) {
    if (!out.empty() && v[0] < out.back().t)
      throw ParseError(name, no, "time " + std::to_string(v[0]) + " is before the previous line's " +
                                     std::to_string(out.back().t));
    out.push_back({v[0], Pose2(v[1], v[2], v[3])});
  }
  if (out.empty()) throw ParseError(name, 0, "no odometry lines ('t x y theta', one per frame)");
  return out;
}

std::vector<Vec2> parseLandmarks(const std::string& text, const std::string& name) {
  std::vector<Vec2> out;
  for (const auto& [no, v] : numberLines(text, name, 2, "x y")) out.emplace_back(v[0], v[1]);
  if (out.empty()) throw ParseError(name, 0, "no landmarks ('x y', one vertical edge per line)");
  return out;
}

Pose2 parseInitialPose(const std::string& text, const std::string& name) {
  const auto lines = numberLines(text, name, 3, "x y theta");
  if (lines.empty()) throw ParseError(name, 0, "no initial pose ('x y theta')");
  if (lines.size() > 1) throw ParseError(name, lines[1].first, "more than one initial pose");
  const auto& v = lines.front().second;
  return {v[0], v[1], v[2]};
}

std::vector<OdometryRecord> readOdometryFile(const std::string& path) { return parseOdometry(readText(path), path); }
std::vector<Vec2> readLandmarksFile(const std::string& path) { return parseLandmarks(readText(path), path); }
Pose2 readInitialPoseFile(const std::string& path) { return parseInitialPose(readText(path), path); }

DriveDir readDriveDir(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw IoError("drive directory " + dir + " does not exist or is not a directory");
  if (fs::is_empty(dir, ec))
    throw IoError("drive directory " + dir +
                  " is empty: it must hold mirror.yaml, frames/NNNNNN.png, odometry.txt, landmarks.txt and "
                  "initial_pose.txt");
  DriveDir d;
  d.dir = dir;
  const fs::path root(dir);
  d.mirror_path = (root / "mirror.yaml").string();
  for (const char* f : {"mirror.yaml", "odometry.txt", "landmarks.txt", "initial_pose.txt"})
    if (!fs::is_regular_file(root / f, ec)) throw IoError("drive directory " + dir + " has no " + f);
  const fs::path frames = root / "frames";
  if (!fs::is_directory(frames, ec)) throw IoError("drive directory " + dir + " has no frames/ directory");

  // Frames: NNNNNN.png, six digits, consecutive from 000000. Other files are not frames.
  std::map<long, std::string> numbered;
  for (const auto& e : fs::directory_iterator(frames, ec)) {
    const std::string n = e.path().filename().string();
    if (n.size() != 10 || n.substr(6) != ".png") continue;
    bool digits = true;
    for (int i = 0; i < 6; ++i) digits = digits && n[i] >= '0' && n[i] <= '9';
    if (digits) numbered[std::stol(n.substr(0, 6))] = e.path().string();
  }
  if (ec) throw IoError("cannot list " + frames.string() + ": " + ec.message());
  if (numbered.empty()) throw IoError(frames.string() + " holds no frames (000000.png, 000001.png, ...)");
  long expect = 0;
  for (const auto& [k, p] : numbered) {
    if (k != expect) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%06ld", expect);
      throw IoError(frames.string() + ": frame " + buf + ".png is missing (frames are numbered from 000000, "
                    "consecutive)");
    }
    d.frames.push_back(p);
    ++expect;
  }

  const std::string odo = (root / "odometry.txt").string();
  d.odometry = readOdometryFile(odo);
  if (d.odometry.size() != d.frames.size())
    throw ParseError(odo, 0, "has " + std::to_string(d.odometry.size()) + " poses for " +
                                 std::to_string(d.frames.size()) + " frames (one line per frame)");
  d.landmarks = readLandmarksFile((root / "landmarks.txt").string());
  d.initial_pose = readInitialPoseFile((root / "initial_pose.txt").string());
  return d;
}

}  // namespace selfloc::omni
