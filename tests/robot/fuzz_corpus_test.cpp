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
TEST(FuzzCorpus, FloorcamFiles) { EXPECT_GE(feedCorpus("floorcam_files", fuzz::fuzzFloorcamFiles), 1u); }
TEST(FuzzCorpus, Image) { EXPECT_GE(feedCorpus("image", fuzz::fuzzImage), 2u); }
TEST(FuzzCorpus, OmniFiles) { EXPECT_GE(feedCorpus("omni_files", fuzz::fuzzOmniFiles), 2u); }
TEST(FuzzCorpus, ServiceFrame) { EXPECT_GE(feedCorpus("service_frame", fuzz::fuzzServiceFrame), 1u); }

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
  const auto parts = [&](const char* file) {
    std::ifstream in(c / file, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::vector<std::string> out(1);
    for (char ch : bytes) {
      if (ch == '\0') out.emplace_back();
      else out.back().push_back(ch);
    }
    return out;
  };
  const auto calib = parts("floorcam_files/calib_and_poses.txt");
  ASSERT_EQ(calib.size(), 2u);
  EXPECT_EQ(floorcam::parseCalibrationYaml(calib[0], "calib").image_width, 768);
  EXPECT_GE(floorcam::parsePosesText(calib[1], "poses").size(), 3u);
  for (const char* f : {"omni_files/cone_drive.txt", "omni_files/multipart_drive.txt"}) {
    const auto drive = parts(f);
    ASSERT_EQ(drive.size(), 4u) << f;
    omni::parseMirrorYaml(drive[0], f);
    EXPECT_GE(omni::parseOdometry(drive[1], f).size(), 2u) << f;
    EXPECT_GE(omni::parseLandmarks(drive[2], f).size(), 2u) << f;
    omni::parseInitialPose(drive[3], f);
  }
  for (const char* f : {"image/frame_128x96.png", "image/frame_128x96.jpg", "image/grey_96x72.png"}) {
    std::ifstream in(c / f, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    EXPECT_GE(floorcam::decodeColorImage(bytes, f).cols, 96) << f;
  }
  v1::Frame frame;
  std::ifstream in(c / "service_frame/scan181.bin", std::ios::binary);
  const std::string wire((std::istreambuf_iterator<char>(in)), {});
  ASSERT_TRUE(frame.ParseFromString(wire));
  EXPECT_EQ(service::fromProto(frame, {"m", "m.yaml"}, 10000).scan.ranges.size(), 181u);
}

}  // namespace
}  // namespace selfloc
