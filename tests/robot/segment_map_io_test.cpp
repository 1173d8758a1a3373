#include "robot/io/segment_map_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "engine/error.h"
#include "robot/protocols/integration_outputs.h"
#include "temp_dir.h"

namespace selfloc {
namespace {

namespace fs = std::filesystem;
using SegmentMapFile = testing::TempDirTest;

std::string slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

const std::string kHeader = "# selfloc segment map v1\n";

// Expects readSegmentMap(path) to throw a ParseError at `line` whose message contains `words`.
void expectParseError(const std::string& path, std::size_t line, const std::string& words) {
  try {
    readSegmentMap(path);
    ADD_FAILURE() << "no ParseError for " << path;
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(e.message().find(words), std::string::npos) << "'" << e.message() << "' lacks '" << words << "'";
  }
}

TEST_F(SegmentMapFile, RoundTripIsExactToThePrintedPrecision) {
  const std::vector<Segment> segments{
      {{0, 0}, {1, 0}},
      {{-12.3456789, 0.0000004}, {3.1415926535, -2.7182818}},
      {{123456.789012345, -98765.4321}, {123457.0, -98765.0}},
      {{1e-7, 0}, {0, 1e-3}},
  };
  const std::string p = path("map.txt");
  writeSegmentMap(p, segments, "made by a test\nsecond comment line");
  const std::string text = slurp(p);
  EXPECT_EQ(text.rfind(kHeader, 0), 0u) << text;
  EXPECT_NE(text.find("# made by a test\n# second comment line\n"), std::string::npos) << text;
  EXPECT_NE(text.find("-12.345679 0.000000 3.141593 -2.718282\n"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(p + ".tmp"));

  const std::vector<Segment> back = readSegmentMap(p);
  ASSERT_EQ(back.size(), segments.size());
  for (std::size_t k = 0; k < segments.size(); ++k) {
    // Each value is the printed one: half a micrometre from the original at most...
    for (int c = 0; c < 2; ++c) {
      EXPECT_NEAR(back[k].a[c], segments[k].a[c], 5e-7 * (1 + 1e-9 * std::abs(segments[k].a[c]))) << k;
      EXPECT_NEAR(back[k].b[c], segments[k].b[c], 5e-7 * (1 + 1e-9 * std::abs(segments[k].b[c]))) << k;
    }
  }
  // ... and printing what was read gives the same file, byte for byte.
  EXPECT_EQ(formatSegmentMap(back, "made by a test\nsecond comment line"), text);
}

TEST_F(SegmentMapFile, CommentsBlankLinesTabsCrLfAndPlusSigns) {
  const std::string p = write("m.txt", "# selfloc segment map v1\r\n"
                                       "# a comment\r\n"
                                       "\r\n"
                                       "   \t\r\n"
                                       "0 0 1 0   # the south wall\r\n"
                                       "\t+2.5\t-1e-1  3  4\r\n"
                                       "  # indented comment\n"
                                       "5 5 6 6");  // no final newline
  const auto s = readSegmentMap(p);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].b, Vec2(1, 0));
  EXPECT_EQ(s[1].a, Vec2(2.5, -0.1));
  EXPECT_EQ(s[1].b, Vec2(3, 4));
  EXPECT_EQ(s[2].a, Vec2(5, 5));
}

TEST_F(SegmentMapFile, DirectionIsKept) {
  // a -> b and b -> a are two different surfaces (the seen side is on the left).
  const std::string p = path("d.txt");
  writeSegmentMap(p, {{{0, 0}, {2, 0}}, {{2, -0.1}, {0, -0.1}}});
  const auto s = readSegmentMap(p);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_GT(s[0].b.x(), s[0].a.x());
  EXPECT_LT(s[1].b.x(), s[1].a.x());
}

TEST_F(SegmentMapFile, WriterRejectsWhatTheReaderWouldAndWritesNothing) {
  const std::string p = path("bad.txt");
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  EXPECT_THROW(writeSegmentMap(p, {}), InvalidArgument);
  EXPECT_THROW(writeSegmentMap(p, {{{0, 0}, {nan, 0}}}), InvalidArgument);
  EXPECT_THROW(writeSegmentMap(p, {{{0, 0}, {1, 0}}, {{inf, 0}, {1, 0}}}), InvalidArgument);
  EXPECT_THROW(writeSegmentMap(p, {{{1, 1}, {1, 1}}}), InvalidArgument);
  // Not zero, but zero once printed to micrometres.
  EXPECT_THROW(writeSegmentMap(p, {{{1, 1}, {1 + 1e-7, 1}}}), InvalidArgument);
  EXPECT_FALSE(fs::exists(p));
  EXPECT_FALSE(fs::exists(p + ".tmp"));
}

TEST_F(SegmentMapFile, WriteIsAtomicAndUnwritablePlacesAreIoErrors) {
  const std::string p = path("m.txt");
  write("m.txt", "old content");
  writeSegmentMap(p, {{{0, 0}, {1, 0}}});
  EXPECT_EQ(readSegmentMap(p).size(), 1u);
  EXPECT_FALSE(fs::exists(p + ".tmp"));
  EXPECT_THROW(writeSegmentMap("/nonexistent_selfloc_dir/m.txt", {{{0, 0}, {1, 0}}}), IoError);
}

TEST_F(SegmentMapFile, MissingOrWrongHeader) {
  expectParseError(write("a.txt", "0 0 1 0\n"), 1, "missing header");
  expectParseError(write("b.txt", "# selfloc segment map\n0 0 1 0\n"), 1, "missing header");
  expectParseError(write("c.txt", "# a comment first\n# selfloc segment map v1\n0 0 1 0\n"), 1, "missing header");
  expectParseError(write("d.txt", "\n# selfloc segment map v1\n0 0 1 0\n"), 1, "missing header");
  expectParseError(write("e.txt", "# selfloc segment map v2\n0 0 1 0\n"), 1, "version '2'");
  expectParseError(write("f.txt", "P5\n5 4\n255\n"), 1, "missing header");
}

TEST_F(SegmentMapFile, WrongFieldCount) {
  expectParseError(write("a.txt", kHeader + "0 0 1 0\n0 0 1\n"), 3, "expected 4 fields");
  expectParseError(write("b.txt", kHeader + "0 0 1 0 5\n"), 2, "got 5");
  expectParseError(write("c.txt", kHeader + "# c\n\n0\n"), 4, "got 1");
}

TEST_F(SegmentMapFile, NonNumericValues) {
  expectParseError(write("a.txt", kHeader + "0 0 x 0\n"), 2, "field bx 'x' is not a number");
  expectParseError(write("b.txt", kHeader + "0 0 1 0\n1.5m 0 1 0\n"), 3, "field ax");
  expectParseError(write("c.txt", kHeader + "0 0,5 1 0\n"), 2, "field ay");
  expectParseError(write("d.txt", kHeader + "0 0 1 --1\n"), 2, "field by");
  expectParseError(write("e.txt", kHeader + "0 0 1 +\n"), 2, "field by");
  expectParseError(write("f.txt", kHeader + "0 0 1 1e999\n"), 2, "field by");  // out of range
}

TEST_F(SegmentMapFile, NanAndInfinity) {
  expectParseError(write("a.txt", kHeader + "nan 0 1 0\n"), 2, "field ax 'nan' is not finite");
  expectParseError(write("b.txt", kHeader + "0 inf 1 0\n"), 2, "not finite");
  expectParseError(write("c.txt", kHeader + "0 0 -infinity 0\n"), 2, "not finite");
  expectParseError(write("d.txt", kHeader + "0 0 1 NAN\n"), 2, "not finite");
}

TEST_F(SegmentMapFile, ZeroLengthSegment) {
  expectParseError(write("a.txt", kHeader + "0 0 1 0\n2.5 3 2.5 3\n"), 3, "zero-length");
  expectParseError(write("b.txt", kHeader + "0 0 -0 0.0\n"), 2, "zero-length");
}

TEST_F(SegmentMapFile, EmptyFilesAndFilesWithoutSegments) {
  expectParseError(write("a.txt", ""), 0, "empty file");
  expectParseError(write("b.txt", kHeader), 0, "no segments");
  expectParseError(write("c.txt", kHeader + "# only\n\n# comments\n"), 0, "no segments");
}

TEST_F(SegmentMapFile, BinaryGarbage) {
  std::string garbage;
  for (int k = 0; k < 512; ++k) garbage += static_cast<char>((k * 37 + 11) % 256);
  expectParseError(write("a.bin", garbage), 1, "binary data");
  // A NUL inside an otherwise good file, on its line.
  expectParseError(write("b.txt", kHeader + "0 0 1 0\n0 0 1" + std::string(1, '\0') + " 0\n"), 3, "binary data");
  // A gzip file is not a segment map.
  expectParseError(write("c.gz", std::string("\x1f\x8b\x08\x00\x00\x00\x00\x00\x00\x03", 10)), 1, "binary data");
}

TEST_F(SegmentMapFile, UnopenableFilesAreIoErrors) {
  EXPECT_THROW(readSegmentMap(path("missing.txt")), IoError);
  EXPECT_THROW(readSegmentMap(dir_.string()), IoError);
}

// `selfloc integrate`'s outputs: segments.txt holds the merged map at the estimated poses, the SVG
// says how many segments went in and came out, report.json has map_segments.
TEST_F(SegmentMapFile, IntegrationOutputsWriteTheMergedMap) {
  laser::CarmenLog log;
  log.path = "/somewhere/tiny.log";
  IntegrationResult result;
  // Three scans along a corridor, each seeing overlapping pieces of its two walls (in its own frame).
  const std::vector<Segment> world_walls{{{-1, -1}, {8, -1}}, {{8, 1}, {-1, 1}}};
  for (int k = 0; k < 3; ++k) {
    laser::LogScan scan;
    scan.stamp = k;
    scan.pose = Pose2(static_cast<double>(k), 0.0, 0.0);
    log.scans.push_back(scan);
    result.poses.push_back(scan.pose);
    PartialMap map;
    for (const Segment& w : world_walls) {
      const double x0 = std::min(w.a.x(), w.b.x()), x1 = std::max(w.a.x(), w.b.x());
      const double lo = std::max(x0, k - 1.0), hi = std::min(x1, k + 3.0);
      Segment piece = w.a.x() < w.b.x() ? Segment{{lo, w.a.y()}, {hi, w.a.y()}} : Segment{{hi, w.a.y()}, {lo, w.a.y()}};
      map.segments.push_back(piece.transformed(result.poses.back().inverse()));
    }
    result.maps.push_back(map);
  }
  const IntegrationReport report = reportOf(log, result, false, false);
  writeIntegrationOutputs(log, result, report, dir_.string());

  const auto merged = readSegmentMap(path("segments.txt"));
  ASSERT_EQ(merged.size(), 2u);
  for (const Segment& s : merged) {
    EXPECT_NEAR(std::abs(s.a.y()), 1.0, 1e-6);
    EXPECT_NEAR(s.length(), 6.0, 1e-6);  // x from -1 to 5: the pieces seen, not the walls' 9 m
  }
  EXPECT_NE(slurp(path("segments.txt")).find("# 2 segments merged from 6 raw segments of 3 scans of tiny.log"),
            std::string::npos);
  const std::string json = slurp(path("report.json"));
  EXPECT_NE(json.find("\"map_segments\": 2"), std::string::npos) << json;
  EXPECT_NE(json.find("\"map_raw_segments\": 6"), std::string::npos) << json;
  EXPECT_NE(json.find("\"scans\": 3"), std::string::npos) << json;
  const std::string svg = slurp(path("segments.svg"));
  EXPECT_NE(svg.find("2 merged segments from 6 raw segments (3 scans)"), std::string::npos);
  // Two wall lines and the two steps of the trajectory: the raw pieces are not drawn.
  std::size_t lines = 0;
  for (std::size_t at = svg.find("stroke-linecap"); at != std::string::npos; at = svg.find("stroke-linecap", at + 1))
    ++lines;
  EXPECT_EQ(lines, 4u);
}

}  // namespace
}  // namespace selfloc
