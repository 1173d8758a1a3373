// Every file of the fuzzers' corpus (tests/fuzz/corpus/NAME/: the seeds and each crash the fuzzers
// found, kept as a regression) through the harness bodies, in every build: a reader may only answer
// bad input with a selfloc::Error (the ASan/UBSan pass runs this too).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "../fuzz/fuzz_targets.h"

namespace selfloc {
namespace {

namespace fs = std::filesystem;

// Feeds every file of corpus/NAME to `target`; returns how many there were.
std::size_t feedCorpus(const std::string& name, void (*target)(const std::uint8_t*, std::size_t)) {
  const fs::path dir = fs::path(SELFLOC_SOURCE_DIR) / "tests/fuzz/corpus" / name;
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    std::ifstream in(e.path(), std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    SCOPED_TRACE(e.path().string());
    target(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    ++n;
  }
  return n;
}

TEST(FuzzCorpus, Carmen) { EXPECT_GE(feedCorpus("carmen", fuzz::fuzzCarmen), 3u); }
TEST(FuzzCorpus, MapServer) { EXPECT_GE(feedCorpus("map_server", fuzz::fuzzMapServer), 2u); }
TEST(FuzzCorpus, SegmentMap) { EXPECT_GE(feedCorpus("segment_map", fuzz::fuzzSegmentMap), 1u); }
TEST(FuzzCorpus, Tum) { EXPECT_GE(feedCorpus("tum", fuzz::fuzzTum), 1u); }
TEST(FuzzCorpus, Configuration) { EXPECT_GE(feedCorpus("configuration", fuzz::fuzzConfiguration), 3u); }

// The seeds are valid inputs: the harnesses must reach past the readers (a seed that no longer
// parses would leave the fuzzer mutating error paths only).
TEST(FuzzCorpus, SeedsParse) {
  const fs::path c = fs::path(SELFLOC_SOURCE_DIR) / "tests/fuzz/corpus";
  EXPECT_GE(laser::readCarmenLog((c / "carmen/small.log").string()).scans.size(), 3u);
  EXPECT_GE(laser::readCarmenLog((c / "carmen/small.log.gz").string()).scans.size(), 3u);
  EXPECT_EQ(readSegmentMap((c / "segment_map/map.txt").string()).size(), 4u);
  EXPECT_EQ(readTum((c / "tum/traj.tum").string()).size(), 3u);
  for (const char* f : {"room.txt", "room_p5.txt"}) {
    std::ifstream in(c / "map_server" / f, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    const std::size_t cut = bytes.find(fuzz::kImageSeparator);
    ASSERT_NE(cut, std::string::npos) << f;
    fuzz::writeScratch("map.pgm", std::string_view(bytes).substr(cut + fuzz::kImageSeparator.size()));
    const OccupancyGrid g = readMapServer(fuzz::writeScratch("map.yaml", std::string_view(bytes).substr(0, cut)));
    EXPECT_GT(g.width * g.height, 0) << f;
  }
  EXPECT_EQ(config::parseConfiguration("threads: 2\n", "t.yaml").threads, 2);
}

}  // namespace
}  // namespace selfloc
