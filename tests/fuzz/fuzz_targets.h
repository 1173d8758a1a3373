#pragma once
// The bodies of the libFuzzer harnesses (fuzz_*.cpp) and of the corpus regression test
// (tests/robot/fuzz_corpus_test.cpp): each feeds one input to a reader (and what follows it in the
// commands) and lets only selfloc::Error through as the expected outcome of bad input. Anything else
// (a crash, a sanitizer report, std::bad_alloc, a hang) is a finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>

#include "engine/error.h"
#include "engine/grid/vectorize.h"
#include "robot/config/configuration.h"
#include "robot/io/map_io.h"
#include "robot/io/segment_map_io.h"
#include "robot/io/trajectory.h"
#include "robot/service/frame_convert.h"
#include "sensors/floorcam/calibration_io.h"
#include "sensors/floorcam/floor_analysis.h"
#include "sensors/floorcam/image_io.h"
#include "sensors/omni/drive_dir.h"
#include "sensors/omni/mirror_model.h"
#include "sensors/laser/carmen_log.h"
#include "sensors/laser/segment_extraction.h"

namespace selfloc::fuzz {

// The map_server harness's input: the YAML, this line, then the image.
inline constexpr std::string_view kImageSeparator = "\n--- map.pgm ---\n";

// A scratch folder of this process for the readers that take a path.
inline std::filesystem::path scratch() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("selfloc_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline std::string writeScratch(const std::string& name, std::string_view bytes) {
  const std::string path = (scratch() / name).string();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) std::abort();
  std::fwrite(bytes.data(), 1, bytes.size(), f);
  std::fclose(f);
  return path;
}

template <class F>
void expectOnlySelflocErrors(F&& f) {
  try {
    f();
  } catch (const Error&) {
    // A clear error is the right answer to bad input.
  }
}

// CARMEN reader (both modes) and segment extraction of the first scans.
inline void fuzzCarmen(const std::uint8_t* data, std::size_t size) {
  const std::string path = writeScratch("log", std::string_view(reinterpret_cast<const char*>(data), size));
  for (bool skip : {false, true}) {
    expectOnlySelflocErrors([&] {
      laser::ReadOptions o;
      o.skip_bad_lines = skip;
      const laser::CarmenLog log = laser::readCarmenLog(path, o);
      for (std::size_t k = 0; k < log.scans.size() && k < 4; ++k) laser::extractPartialMap(log.scans[k].scan);
    });
  }
}

// map_server YAML + PGM, then vectorization of the grid into walls.
inline void fuzzMapServer(const std::uint8_t* data, std::size_t size) {
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  const std::size_t cut = in.find(kImageSeparator);
  const std::string_view yaml = in.substr(0, cut);
  const std::string_view pgm = cut == std::string_view::npos ? std::string_view() : in.substr(cut + kImageSeparator.size());
  writeScratch("map.pgm", pgm);
  const std::string path = writeScratch("map.yaml", yaml);
  expectOnlySelflocErrors([&] {
    const OccupancyGrid grid = readMapServer(path);
    vectorizeGrid(grid);
  });
}

inline void fuzzSegmentMap(const std::uint8_t* data, std::size_t size) {
  const std::string path = writeScratch("segments.txt", std::string_view(reinterpret_cast<const char*>(data), size));
  expectOnlySelflocErrors([&] { readSegmentMap(path); });
}

inline void fuzzTum(const std::uint8_t* data, std::size_t size) {
  const std::string path = writeScratch("trajectory.tum", std::string_view(reinterpret_cast<const char*>(data), size));
  expectOnlySelflocErrors([&] { readTum(path); });
}

// The configuration reader, and the writer on what it accepted (the writer's output must read back).
inline void fuzzConfiguration(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  expectOnlySelflocErrors([&] {
    const config::Configuration c = config::parseConfiguration(text, "fuzz.yaml");
    config::parseConfiguration(config::configurationYaml(c), "written.yaml");
  });
}

// The floor camera's text inputs (CAMERA.md section 1): CALIB.yaml, then POSES.txt, split at the
// first NUL byte; a calibration that reads must write and read back.
inline void fuzzFloorcamFiles(const std::uint8_t* data, std::size_t size) {
  const std::string in(reinterpret_cast<const char*>(data), size);
  const std::size_t cut = in.find('\0');
  expectOnlySelflocErrors([&] {
    const vision::FloorCalibration c = floorcam::parseCalibrationYaml(in.substr(0, cut), "calib.yaml");
    floorcam::parseCalibrationYaml(floorcam::formatCalibrationYaml(c), "written.yaml");
  });
  if (cut != std::string::npos)
    expectOnlySelflocErrors([&] { floorcam::parsePosesText(in.substr(cut + 1), "poses.txt"); });
}

// A camera frame (PNG, JPEG or anything OpenCV decodes) through the floor analysis. Frames larger
// than four VGA images are decoded but not analyzed: the analysis is linear in the pixels and the
// harness's per-input timeout is about the reader.
inline void fuzzImage(const std::uint8_t* data, std::size_t size) {
  expectOnlySelflocErrors([&] {
    const cv::Mat bgr = floorcam::decodeColorImage(std::string(reinterpret_cast<const char*>(data), size), "frame.png");
    if (bgr.total() > 4u * 640u * 480u) return;
    static floorcam::FloorAnalyzer analyzer;
    analyzer.analyze(bgr);
  });
}

// The omni camera's inputs (CAMERA.md section 2): MIRROR.yaml, then the drive directory's
// odometry, landmarks and initial pose, split at NUL bytes.
inline void fuzzOmniFiles(const std::uint8_t* data, std::size_t size) {
  const std::string in(reinterpret_cast<const char*>(data), size);
  std::string part[4];
  for (std::size_t k = 0, from = 0; k < 4 && from <= in.size(); ++k) {
    const std::size_t cut = k == 3 ? std::string::npos : in.find('\0', from);
    part[k] = in.substr(from, cut == std::string::npos ? std::string::npos : cut - from);
    if (cut == std::string::npos) break;
    from = cut + 1;
  }
  expectOnlySelflocErrors([&] {
    const omni::OmniSensor s = omni::parseMirrorYaml(part[0], "mirror.yaml");
    omni::floorBands(s);
    omni::rimImageRadius(s);
    omni::parseMirrorYaml(omni::formatMirrorYaml(s), "written.yaml");
  });
  expectOnlySelflocErrors([&] { omni::parseOdometry(part[1], "odometry.txt"); });
  expectOnlySelflocErrors([&] { omni::parseLandmarks(part[2], "landmarks.txt"); });
  expectOnlySelflocErrors([&] { omni::parseInitialPose(part[3], "initial_pose.txt"); });
}

// A service message as the server receives it: the wire bytes of a Frame, converted and checked as
// a session frame, and the scan's partial map.
inline void fuzzServiceFrame(const std::uint8_t* data, std::size_t size) {
  v1::Frame frame;
  if (!frame.ParseFromArray(data, static_cast<int>(size))) return;  // gRPC refuses it before us
  const service::MapName map{"fuzz", "fuzz.yaml"};
  expectOnlySelflocErrors([&] {
    const service::SessionFrame f = service::fromProto(frame, map, 10000);
    laser::extractPartialMap(f.scan);
  });
}

}  // namespace selfloc::fuzz
