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

}  // namespace selfloc::fuzz
