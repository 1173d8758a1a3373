#include "robot/io/map_io.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "engine/error.h"

namespace selfloc {
namespace {

namespace fs = std::filesystem;

class MapIo : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("selfloc_map_io_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  // No PATH.tmp may be left behind by an atomic write.
  void expectNoTmpFiles() const {
    for (const auto& e : fs::recursive_directory_iterator(dir_))
      EXPECT_NE(e.path().extension(), ".tmp") << e.path();
  }
  fs::path dir_;
};

std::string slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  EXPECT_TRUE(in) << p;
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A grid with cells of every state, away from the world origin:
//   row y = 0:  (-2, 0) free, (-1 .. 2, 0) unknown (never observed)
//   rows -2, -1: (-2, y) free, the rest unknown
//   row y = -3: (-2 .. 1, -3) free, (2, -3) obstacle
// Bounds x -2 .. 2, y -3 .. 0: 5 x 4 cells, origin (-0.10, -0.15).
VoteGrid sampleGrid() {
  VoteGridOptions o;
  o.free_threshold = 1;
  o.occupied_threshold = -3;
  o.hit_margin = 0;  // the picture below is of exact traversals
  VoteGrid g(o);
  g.addRay({-0.075, -0.125}, {0.125, -0.125}, true);
  g.addRay({-0.075, -0.125}, {-0.075, 0.075}, false);
  return g;
}

struct Pgm {
  int width = 0, height = 0, maxval = 0;
  std::vector<std::uint8_t> pixels;
  int at(int col, int row) const { return pixels[static_cast<std::size_t>(row * width + col)]; }
};

Pgm readPgm(const std::string& file) {
  const std::string s = slurp(file);
  std::istringstream in(s);
  std::string magic;
  Pgm p;
  in >> magic >> p.width >> p.height >> p.maxval;
  EXPECT_EQ(magic, "P5");
  in.get();  // the single whitespace before the raster
  const std::size_t start = static_cast<std::size_t>(in.tellg());
  EXPECT_EQ(s.size() - start, static_cast<std::size_t>(p.width * p.height));
  p.pixels.assign(s.begin() + static_cast<std::ptrdiff_t>(start), s.end());
  return p;
}

std::map<std::string, std::string> readYaml(const std::string& file) {
  std::map<std::string, std::string> kv;
  std::istringstream in(slurp(file));
  std::string line;
  while (std::getline(in, line)) {
    const auto colon = line.find(": ");
    EXPECT_NE(colon, std::string::npos) << line;
    if (colon != std::string::npos) kv[line.substr(0, colon)] = line.substr(colon + 2);
  }
  return kv;
}

TEST_F(MapIo, PgmHeaderSizeAndPixelsRowZeroAtTheTop) {
  const VoteGrid g = sampleGrid();
  ASSERT_EQ(g.width(), 5);
  ASSERT_EQ(g.height(), 4);
  writeMapServer(g, path("map.yaml"), "map.pgm");
  const std::string raw = slurp(path("map.pgm"));
  EXPECT_EQ(raw.substr(0, 13), "P5\n5 4\n255\n\xfe\xcd");
  const Pgm p = readPgm(path("map.pgm"));
  EXPECT_EQ(p.width, 5);
  EXPECT_EQ(p.height, 4);
  EXPECT_EQ(p.maxval, 255);
  // Top row (y = 0): free at the left, unknown elsewhere.
  EXPECT_EQ(p.at(0, 0), 254);
  for (int c = 1; c < 5; ++c) EXPECT_EQ(p.at(c, 0), 205) << c;
  for (int r = 1; r <= 2; ++r) {
    EXPECT_EQ(p.at(0, r), 254);
    EXPECT_EQ(p.at(3, r), 205);
  }
  // Bottom row (y = -3): four free cells then the obstacle.
  for (int c = 0; c < 4; ++c) EXPECT_EQ(p.at(c, 3), 254) << c;
  EXPECT_EQ(p.at(4, 3), 0);
  expectNoTmpFiles();
}

TEST_F(MapIo, YamlKeysAndOrigin) {
  writeMapServer(sampleGrid(), path("map.yaml"), "map.pgm");
  auto kv = readYaml(path("map.yaml"));
  EXPECT_EQ(kv.size(), 7u);
  EXPECT_EQ(kv["image"], "map.pgm");
  EXPECT_EQ(kv["mode"], "trinary");
  EXPECT_EQ(kv["resolution"], "0.05");
  EXPECT_EQ(kv["origin"], "[-0.1, -0.15, 0.0]");
  EXPECT_EQ(kv["negate"], "0");
  EXPECT_EQ(kv["occupied_thresh"], "0.65");
  // map_server: free when (255 - px) / 255 < free_thresh; unknown (205) must not pass, free (254) must.
  const double free_thresh = std::stod(kv["free_thresh"]), occ = std::stod(kv["occupied_thresh"]);
  EXPECT_GE((255.0 - 205.0) / 255.0, free_thresh);
  EXPECT_LT((255.0 - 254.0) / 255.0, free_thresh);
  EXPECT_LE((255.0 - 205.0) / 255.0, occ);
  EXPECT_GT((255.0 - 0.0) / 255.0, occ);
  // The origin is the world position of the lower-left pixel's corner: the bottom-left cell.
  const VoteGrid g = sampleGrid();
  EXPECT_EQ(g.worldToCell(g.origin() + Vec2(0.025, 0.025)), (CellIndex{-2, -3}));
  expectNoTmpFiles();
}

TEST_F(MapIo, ImagePathRelativeToTheYamlOrAbsolute) {
  const VoteGrid g = sampleGrid();
  // Relative: written next to the YAML (not into the working directory), named as given.
  fs::create_directories(dir_ / "maps");
  writeMapServer(g, path("maps/a.yaml"), "a.pgm");
  EXPECT_TRUE(fs::exists(dir_ / "maps" / "a.pgm"));
  EXPECT_FALSE(fs::exists("a.pgm"));
  EXPECT_EQ(readYaml(path("maps/a.yaml"))["image"], "a.pgm");
  // Absolute in the YAML's directory: the file name.
  writeMapServer(g, path("b.yaml"), path("b.pgm"));
  EXPECT_EQ(readYaml(path("b.yaml"))["image"], "b.pgm");
  // Absolute elsewhere: the absolute path.
  writeMapServer(g, path("maps/c.yaml"), path("c.pgm"));
  EXPECT_EQ(readYaml(path("maps/c.yaml"))["image"], path("c.pgm"));
  EXPECT_EQ(readPgm(path("c.pgm")).width, 5);
  expectNoTmpFiles();
}

TEST_F(MapIo, EmptyGridIsOneUnknownCell) {
  writeMapServer(VoteGrid{}, path("e.yaml"), "e.pgm");
  const Pgm p = readPgm(path("e.pgm"));
  EXPECT_EQ(p.width, 1);
  EXPECT_EQ(p.height, 1);
  EXPECT_EQ(p.at(0, 0), 205);
  EXPECT_EQ(readYaml(path("e.yaml"))["origin"], "[0.0, 0.0, 0.0]");
}

TEST_F(MapIo, UnwritableDirectoryIsAnIoError) {
  const std::string bad = "/nonexistent_selfloc_dir/sub";
  EXPECT_THROW(writeMapServer(sampleGrid(), bad + "/m.yaml", "m.pgm"), IoError);
  EXPECT_THROW(writeMapServer(sampleGrid(), path("m.yaml"), bad + "/m.pgm"), IoError);
  EXPECT_FALSE(fs::exists(path("m.yaml")));  // no YAML naming a missing image
  EXPECT_THROW(writeMapPng(sampleGrid(), {}, bad + "/m.png"), IoError);
  expectNoTmpFiles();
}

// ---- PNG ------------------------------------------------------------------------------------------

struct Png {
  std::uint32_t width = 0, height = 0;
  cv::Mat bgr;  // as OpenCV decodes it: 8-bit, 3 channels
  std::array<int, 3> at(std::uint32_t x, std::uint32_t y) const {  // red, green, blue
    const cv::Vec3b c = bgr.at<cv::Vec3b>(static_cast<int>(y), static_cast<int>(x));
    return {c[2], c[1], c[0]};
  }
};

// The PNG as libpng (through OpenCV) decodes it: the signature, then 8-bit RGB without alpha.
Png readPng(const std::string& file) {
  EXPECT_EQ(slurp(file).substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  Png p;
  p.bgr = cv::imread(file, cv::IMREAD_UNCHANGED);
  EXPECT_FALSE(p.bgr.empty()) << file;
  EXPECT_EQ(p.bgr.type(), CV_8UC3) << file;
  p.width = static_cast<std::uint32_t>(p.bgr.cols);
  p.height = static_cast<std::uint32_t>(p.bgr.rows);
  return p;
}

bool isLightGrey(const std::array<int, 3>& c) { return c[0] == c[1] && c[1] == c[2] && c[0] > 200; }
bool isDarkGrey(const std::array<int, 3>& c) { return c[0] == c[1] && c[1] == c[2] && c[0] < 80; }
bool isMidGrey(const std::array<int, 3>& c) { return c[0] == c[1] && c[1] == c[2] && c[0] >= 80 && c[0] <= 200; }

TEST_F(MapIo, PngSignatureHeaderAndPixels) {
  const VoteGrid g = sampleGrid();
  writeMapPng(g, {}, path("m.png"), 3);
  const Png p = readPng(path("m.png"));
  EXPECT_EQ(p.width, 15u);  // 5 cells x 3
  EXPECT_EQ(p.height, 12u);
  // Same layout as the PGM, each cell a 3 x 3 block.
  for (std::uint32_t dy = 0; dy < 3; ++dy)
    for (std::uint32_t dx = 0; dx < 3; ++dx) {
      EXPECT_TRUE(isLightGrey(p.at(dx, dy)));           // cell (-2, 0): free, top-left
      EXPECT_TRUE(isMidGrey(p.at(12 + dx, dy)));        // cell (2, 0): unknown, top-right
      EXPECT_TRUE(isDarkGrey(p.at(12 + dx, 9 + dy)));   // cell (2, -3): obstacle, bottom-right
      EXPECT_TRUE(isLightGrey(p.at(9 + dx, 9 + dy)));   // cell (1, -3): free
    }
  expectNoTmpFiles();
}

TEST_F(MapIo, PngDrawsTheTrajectoryAndMarksItsEnds) {
  VoteGridOptions o;
  o.resolution = 0.1;
  o.free_threshold = 1;
  o.occupied_threshold = -3;
  VoteGrid g(o);
  g.addRay({0.55, 1.05}, {1.55, 1.05}, true);  // cells (5 .. 14, 10) free, (15, 10) obstacle
  // An L: along the bottom row, then up the right column; the picture widens to hold it (20 x 20).
  const std::vector<Pose2> traj = {{0.05, 0.05, 0.0}, {1.95, 0.05, 0.0}, {1.95, 1.95, 1.57}};
  writeMapPng(g, traj, path("t.png"));
  const Png p = readPng(path("t.png"));
  ASSERT_EQ(p.width, 20u);
  ASSERT_EQ(p.height, 20u);
  const auto start = p.at(0, 19), end = p.at(19, 0);
  EXPECT_GT(start[1], 120);  // green
  EXPECT_LT(start[0], 60);
  EXPECT_GT(end[0], 180);  // red
  EXPECT_LT(end[1], 80);
  for (const auto& c : {p.at(10, 19), p.at(19, 10)}) {  // on the polyline, away from the markers
    EXPECT_GT(c[2], 180) << c[0] << " " << c[1] << " " << c[2];  // blue
    EXPECT_LT(c[0], 80);
  }
  EXPECT_TRUE(isLightGrey(p.at(6, 9)));    // cell (6, 10): free
  EXPECT_TRUE(isDarkGrey(p.at(15, 9)));    // cell (15, 10): obstacle
  EXPECT_TRUE(isMidGrey(p.at(5, 5)));      // never observed
  EXPECT_TRUE(isMidGrey(p.at(10, 15)));
  expectNoTmpFiles();
}

TEST_F(MapIo, PngRejectsBadArguments) {
  EXPECT_THROW(writeMapPng(sampleGrid(), {}, path("x.png"), 0), InvalidArgument);
  EXPECT_THROW(writeMapPng(sampleGrid(), {}, path("x.png"), 65), InvalidArgument);
  EXPECT_THROW(writeMapPng(sampleGrid(), {{1e6, 1e6, 0.0}}, path("x.png")), InvalidArgument);  // too large
  EXPECT_FALSE(fs::exists(path("x.png")));
  // An empty grid without a trajectory is one unknown pixel.
  writeMapPng(VoteGrid{}, {}, path("e.png"));
  const Png p = readPng(path("e.png"));
  EXPECT_EQ(p.width, 1u);
  EXPECT_TRUE(isMidGrey(p.at(0, 0)));
}

}  // namespace
}  // namespace selfloc
