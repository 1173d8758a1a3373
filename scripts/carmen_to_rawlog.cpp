// A CARMEN log (plain text on stdin) as an MRPT rawlog of (action, sensory frame) pairs, for the peer
// column of scripts/p3_table.sh (MRPT's icp-slam). Written for these logs because MRPT's carmen2rawlog
// takes the FLASER pose fields (the reference poses in the "corrected" logs), gives 180-ray fans a
// 90-degree span and equal stamps. Here:
//  - the odometry is the ODOM stream's increments between consecutive readings, credited to the scan
//    interval of the later reading and skipping the reset the corrected logs make to the reference pose
//    after each scan: the rule of selfloc's own prior (sensors/laser/odometry.cpp), so both programs get
//    the same odometry; an interval without a reading gets a zero increment;
//  - the fan is BENCHMARK.md's: n odd a_k = -pi/2 + k pi/(n-1); n even a_k = -pi/2 + k pi/n (a span
//    of pi (n-1)/n, centred by a yaw of the sensor pose of -pi/(2n));
//  - ranges are valid when 0.05 < r < min(40, 0.99 * the log's largest range);
//  - each observation has its FLASER ipc stamp, or, when those are not strictly increasing (csail's
//    all print 1.13486e+09, orebro's are 0), its scan index in seconds: icp-slam's pose extrapolation
//    divides by the time between odometry readings and fails on equal stamps;
//  - PARAM robot_frontlaser_offset puts the laser at (d, 0) on the robot.
// Also writes OUT.stamps: one line per scan, its index and ipc stamp (%.6f), to name icp-slam's poses.
// Build: g++ -O2 -std=c++17 carmen_to_rawlog.cpp $(pkg-config --cflags --libs mrpt-obs) -o carmen_to_rawlog
// Usage: zcat -f LOG | carmen_to_rawlog OUT.rawlog
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/poses/CPose3D.h>
#include <mrpt/serialization/CArchive.h>
#include <mrpt/system/datetime.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Pose {
  double x = 0, y = 0, t = 0;
};
double wrap(double a) { return std::remainder(a, 2 * M_PI); }
Pose compose(const Pose& a, const Pose& b) {
  return {a.x + std::cos(a.t) * b.x - std::sin(a.t) * b.y, a.y + std::sin(a.t) * b.x + std::cos(a.t) * b.y,
          wrap(a.t + b.t)};
}
Pose between(const Pose& a, const Pose& b) {  // a^-1 b
  const double dx = b.x - a.x, dy = b.y - a.y;
  return {std::cos(a.t) * dx + std::sin(a.t) * dy, -std::sin(a.t) * dx + std::cos(a.t) * dy, wrap(b.t - a.t)};
}
bool same(const Pose& a, const Pose& b) {
  return std::abs(a.x - b.x) < 1e-6 && std::abs(a.y - b.y) < 1e-6 && std::abs(wrap(a.t - b.t)) < 1e-6;
}

struct Scan {
  std::vector<double> ranges;
  Pose pose;
  double stamp = 0;
  std::size_t line = 0;
};
struct Odom {
  Pose pose;
  std::size_t line = 0;
};

[[noreturn]] void fail(std::size_t line, const std::string& what) {
  std::fprintf(stderr, "carmen_to_rawlog: error: stdin:%zu: %s\n", line, what.c_str());
  std::exit(1);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: zcat -f LOG | carmen_to_rawlog OUT.rawlog\n");
    return 2;
  }
  std::vector<Scan> scans;
  std::vector<Odom> odom;
  double offset = 0, largest = 0;
  std::string text;
  for (std::size_t line = 1; std::getline(std::cin, text); ++line) {
    std::istringstream in(text);
    std::string kind;
    in >> kind;
    if (kind == "PARAM") {
      std::string name;
      in >> name;
      if (name == "robot_frontlaser_offset" && !(in >> offset)) fail(line, "bad robot_frontlaser_offset");
    } else if (kind == "ODOM") {
      Odom o;
      if (!(in >> o.pose.x >> o.pose.y >> o.pose.t)) fail(line, "bad ODOM line");
      o.line = line;
      odom.push_back(o);
    } else if (kind == "FLASER") {
      std::size_t n = 0;
      if (!(in >> n) || n < 2 || n > 10000) fail(line, "bad ray count");
      Scan s;
      s.ranges.resize(n);
      for (double& r : s.ranges)
        if (!(in >> r)) fail(line, "truncated ranges");
      double ox, oy, ot;
      if (!(in >> s.pose.x >> s.pose.y >> s.pose.t >> ox >> oy >> ot >> s.stamp)) fail(line, "truncated FLASER line");
      s.line = line;
      largest = std::max(largest, *std::max_element(s.ranges.begin(), s.ranges.end()));
      scans.push_back(std::move(s));
    }
  }
  if (scans.empty()) fail(0, "no FLASER line");

  // Odometry increments between consecutive scans (sensors/laser/odometry.cpp's rule).
  const std::size_t n = scans.size();
  std::vector<Pose> inc(n);  // inc[k]: scan k-1 -> scan k
  std::size_t s = 0, resets = 0, measured = 0;
  std::vector<bool> got(n, false);
  for (std::size_t r = 0; r < odom.size(); ++r) {
    while (s < n && scans[s].line < odom[r].line) ++s;
    if (r == 0 || s == 0 || s >= n) continue;
    const Scan& prev_scan = scans[s - 1];
    if (odom[r - 1].line < prev_scan.line && same(odom[r].pose, prev_scan.pose)) {
      ++resets;
      continue;
    }
    inc[s] = compose(inc[s], between(odom[r - 1].pose, odom[r].pose));
    got[s] = true;
  }
  for (std::size_t k = 1; k < n; ++k) measured += got[k];

  bool increasing = true;
  for (std::size_t k = 1; k < n; ++k) increasing = increasing && scans[k].stamp > scans[k - 1].stamp;
  if (!increasing)
    for (std::size_t k = 0; k < n; ++k) scans[k].stamp = static_cast<double>(k);

  const double max_valid = std::min(40.0, 0.99 * largest);
  mrpt::io::CFileGZOutputStream file(argv[1]);
  auto arch = mrpt::serialization::archiveFrom(file);
  const std::string stamps_path = std::string(argv[1]) + ".stamps";
  std::FILE* stamps = std::fopen(stamps_path.c_str(), "w");
  if (!stamps) fail(0, "cannot write " + stamps_path);
  for (std::size_t k = 0; k < n; ++k) {
    const Scan& sc = scans[k];
    const auto t = mrpt::Clock::fromDouble(sc.stamp);
    mrpt::obs::CActionCollection acts;
    mrpt::obs::CActionRobotMovement2D act;
    mrpt::obs::CActionRobotMovement2D::TMotionModelOptions model;
    act.computeFromOdometry(mrpt::poses::CPose2D(inc[k].x, inc[k].y, inc[k].t), model);
    act.timestamp = t;
    acts.insert(act);
    arch << acts;

    const std::size_t rays = sc.ranges.size();
    auto obs = mrpt::obs::CObservation2DRangeScan::Create();
    obs->timestamp = t;
    obs->sensorLabel = "FLASER";
    obs->rightToLeft = true;
    const bool odd = rays % 2 == 1;
    obs->aperture = static_cast<float>(odd ? M_PI : M_PI * static_cast<double>(rays - 1) / static_cast<double>(rays));
    obs->sensorPose = mrpt::poses::CPose3D(offset, 0, 0, odd ? 0.0 : -M_PI / (2.0 * static_cast<double>(rays)), 0, 0);
    obs->maxRange = static_cast<float>(max_valid);
    obs->resizeScan(rays);
    for (std::size_t i = 0; i < rays; ++i) {
      const double r = sc.ranges[i];
      obs->setScanRange(i, static_cast<float>(r));
      obs->setScanRangeValidity(i, r > 0.05 && r < max_valid);
    }
    mrpt::obs::CSensoryFrame sf;
    sf.insert(obs);
    arch << sf;
    std::fprintf(stamps, "%zu %.6f\n", k, sc.stamp);
  }
  std::fclose(stamps);
  std::fprintf(stderr,
               "carmen_to_rawlog: %zu scans, %zu of %zu intervals with odometry (%zu resets skipped), stamps: %s -> %s\n",
               n, measured, n > 0 ? n - 1 : 0, resets, increasing ? "ipc" : "scan indices", argv[1]);
  return 0;
}
