// Hostile map_server maps (issue #19 items 1 and 5): an absurd resolution or origin is a ParseError
// naming the YAML file and the key's line, before anything is allocated or vectorized.
#include <gtest/gtest.h>

#include <string>

#include "engine/error.h"
#include "engine/grid/cell_limit.h"
#include "robot/io/line_reader.h"
#include "robot/io/map_io.h"
#include "robot/io/segment_map_io.h"
#include "robot/io/trajectory.h"
#include "temp_dir.h"

namespace selfloc {
namespace {

class MapServerLimits : public testing::TempDirTest {
 protected:
  std::string yaml(const std::string& resolution, const std::string& origin) {
    write("map.pgm", "P2\n3 2\n255\n254 205 0\n0 254 254\n");
    return write("map.yaml", "image: map.pgm\nresolution: " + resolution + "\norigin: " + origin +
                                 "\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
  }
  void expectError(const std::string& file, std::size_t line, const std::string& part) {
    try {
      readMapServer(file);
      ADD_FAILURE() << "no error; expected '" << part << "'";
    } catch (const ParseError& e) {
      EXPECT_EQ(e.file(), file) << e.what();
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_NE(e.message().find(part), std::string::npos) << e.what();
    }
  }
};

TEST_F(MapServerLimits, ResolutionOutOfRange) {
  expectError(yaml("1e12", "[0, 0, 0]"), 2, "out of range");
  expectError(yaml("1e-12", "[0, 0, 0]"), 2, "out of range");
  EXPECT_NO_THROW(readMapServer(yaml("0.05", "[-10, -10, 0]")));
}

TEST_F(MapServerLimits, OriginOutOfRange) {
  expectError(yaml("0.05", "[1e300, 0, 0]"), 3, "out of range");
  expectError(yaml("0.05", "[0, -1e9, 0]"), 3, "out of range");
  // The far corner counts too: 3 pixels of 1e6 m from 9.9e7 m.
  expectError(yaml("1e6", "[9.9e7, 0, 0]"), 2, "far corner");
}

TEST_F(MapServerLimits, ImageOverTheCellCap) {
  const std::size_t saved = maxCells();
  setMaxCells(5);
  const std::string f = yaml("0.05", "[0, 0, 0]");
  try {
    readMapServer(f);
    ADD_FAILURE() << "no error";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), path("map.pgm")) << e.what();
    EXPECT_NE(e.message().find("max_cells = 5"), std::string::npos) << e.what();
  }
  setMaxCells(saved);
}

// Expects f to throw a ParseError naming `file` at `line` whose message has `part`.
template <class F>
void expectParseError(F&& f, const std::string& file, std::size_t line, const std::string& part) {
  try {
    f();
    ADD_FAILURE() << "no error; expected '" << part << "'";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), file) << e.what();
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(e.message().find(part), std::string::npos) << e.what();
  }
}

using TextReaderBounds = testing::TempDirTest;

TEST_F(TextReaderBounds, TumLineLongerThanTheBound) {
  const std::string pose = "1.0 1 2 0 0 0 0 1\n";
  const std::string f = write("long.tum", pose + "# " + std::string(kMaxLineBytes, 'x') + "\n");
  expectParseError([&] { readTum(f); }, f, 2, "longer than 1048576 bytes");
  EXPECT_EQ(readTum(write("ok.tum", pose + "# " + std::string(1000, 'x') + "\n")).size(), 1u);
}

TEST_F(TextReaderBounds, TumPoseOutOfRange) {
  // x = 1e300 used to give "ATE inf" with exit 0.
  const std::string f = write("far.tum", "1.0 1 2 0 0 0 0 1\n2.0 1e300 2 0 0 0 0 1\n");
  expectParseError([&] { readTum(f); }, f, 2, "out of range");
}

TEST_F(TextReaderBounds, SegmentMapLineLongerThanTheBound) {
  const std::string head = "# selfloc segment map v1\n0 0 1 0\n";
  const std::string f = write("long.txt", head + std::string(kMaxLineBytes + 10, ' ') + "1 1 2 2\n");
  expectParseError([&] { readSegmentMap(f); }, f, 3, "longer than");
}

TEST_F(TextReaderBounds, StreamsWithoutNewline) {
  if (!std::filesystem::exists("/dev/zero")) GTEST_SKIP() << "no /dev/zero";
  expectParseError([] { readTum("/dev/zero"); }, "/dev/zero", 1, "longer than");
  expectParseError([] { readSegmentMap("/dev/zero"); }, "/dev/zero", 1, "longer than");
}

}  // namespace
}  // namespace selfloc
