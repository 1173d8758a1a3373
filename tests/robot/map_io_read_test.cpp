#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "engine/error.h"
#include "engine/grid/occupancy_grid.h"
#include "engine/grid/vote_grid.h"
#include "robot/io/map_io.h"
#include "temp_dir.h"

namespace selfloc {
namespace {

namespace fs = std::filesystem;
using namespace std::string_literals;  // "..."s keeps the NUL bytes of binary fixtures
using testing::TempDirTest;

class ReadMapServer : public TempDirTest {
 protected:
  // A map YAML with every required key; `extra` lines are appended, `drop` removes the line of a key.
  std::string yaml(const std::string& image = "map.pgm", const std::string& extra = "", const std::string& drop = "") {
    std::string y;
    for (const std::string& line : {"image: " + image, std::string("resolution: 0.1"), std::string("origin: [1.5, -2.0, 0.0]"),
                                   std::string("negate: 0"), std::string("occupied_thresh: 0.65"),
                                   std::string("free_thresh: 0.196")})
      if (drop.empty() || line.rfind(drop + ":", 0) != 0) y += line + "\n";
    return y + extra;
  }
  // A 3 x 2 P2 image, top row first: free, unknown, obstacle / obstacle, free, free.
  std::string pgm() const { return "P2\n3 2\n255\n254 205 0\n0 254 254\n"; }

  // Expects readMapServer to throw a ParseError naming `file` at `line` whose message has `part`.
  void expectParseError(const std::string& yaml_file, const std::string& file, std::size_t line, const std::string& part) {
    try {
      readMapServer(yaml_file);
      ADD_FAILURE() << "no error; expected one at " << file << ":" << line << " with '" << part << "'";
    } catch (const ParseError& e) {
      EXPECT_EQ(e.file(), file) << e.what();
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_NE(e.message().find(part), std::string::npos) << e.what() << "  (expected '" << part << "')";
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not a ParseError: " << e.what();
    }
  }
};

// A grid with cells of every state at negative cell indices (as map_io_test's sampleGrid), plus a
// scan so that it is not tiny.
VoteGrid sampleGrid() {
  VoteGridOptions o;
  o.free_threshold = 1;
  o.occupied_threshold = -3;
  VoteGrid g(o);
  g.addRay({-0.075, -0.125}, {0.125, -0.125}, true);
  g.addRay({-0.075, -0.125}, {-0.075, 0.075}, false);
  std::vector<float> ranges(91);
  for (int k = 0; k < 91; ++k) ranges[k] = static_cast<float>(1.2 + 0.3 * std::cos(0.2 * k));
  g.addScan(Pose2(-0.5, -0.4, 0.3), -std::numbers::pi / 4, std::numbers::pi / 180, ranges, 2.0);
  g.addScan(Pose2(-0.5, -0.4, 0.3), -std::numbers::pi / 4, std::numbers::pi / 180, ranges, 2.0);
  return g;
}

void expectSameGrid(const OccupancyGrid& got, const OccupancyGrid& want) {
  ASSERT_EQ(got.width, want.width);
  ASSERT_EQ(got.height, want.height);
  EXPECT_NEAR(got.resolution, want.resolution, 1e-12);
  EXPECT_NEAR(got.origin.x(), want.origin.x(), 1e-9);
  EXPECT_NEAR(got.origin.y(), want.origin.y(), 1e-9);
  for (long y = 0; y < want.height; ++y)
    for (long x = 0; x < want.width; ++x) ASSERT_EQ(got.at(x, y), want.at(x, y)) << x << ", " << y;
}

TEST_F(ReadMapServer, RoundTripsWriteMapServer) {
  const VoteGrid g = sampleGrid();
  ASSERT_GT(g.count(CellState::Free), 50u);
  ASSERT_GT(g.count(CellState::Obstacle), 5u);
  ASSERT_GT(g.count(CellState::Unknown), 50u);
  writeMapServer(g, path("map.yaml"), "map.pgm");
  const OccupancyGrid back = readMapServer(path("map.yaml"));
  expectSameGrid(back, occupancyOf(g));
  EXPECT_NO_THROW(back.validate());

  // An image in another directory, named relative to the YAML's and absolute.
  fs::create_directories(dir_ / "maps" / "img");
  writeMapServer(g, path("maps/rel.yaml"), "img/rel.pgm");
  expectSameGrid(readMapServer(path("maps/rel.yaml")), occupancyOf(g));
  writeMapServer(g, path("maps/abs.yaml"), path("abs.pgm"));
  expectSameGrid(readMapServer(path("maps/abs.yaml")), occupancyOf(g));

  // Image names YAML must quote (blanks, ': ', '#', quotes, a leading '-', a name that reads as a
  // number or a boolean): the emitter quotes them and the reader gets the name back.
  for (const std::string name : {"my map.pgm", "a: b.pgm", "#x.pgm", "it's \"q\".pgm", "-dash.pgm", "1.5", "true"}) {
    SCOPED_TRACE(name);
    writeMapServer(g, path("q.yaml"), name);
    EXPECT_TRUE(fs::exists(dir_ / name));
    expectSameGrid(readMapServer(path("q.yaml")), occupancyOf(g));
  }

  // An empty grid is written as one unknown cell at the origin.
  writeMapServer(VoteGrid{}, path("e.yaml"), "e.pgm");
  const OccupancyGrid e = readMapServer(path("e.yaml"));
  ASSERT_EQ(e.width, 1);
  ASSERT_EQ(e.height, 1);
  EXPECT_EQ(e.at(0, 0), CellState::Unknown);
  EXPECT_EQ(e.origin, Vec2(0, 0));
}

TEST_F(ReadMapServer, PlainPgmRowZeroIsTheTop) {
  write("map.pgm", pgm());
  const OccupancyGrid g = readMapServer(write("map.yaml", yaml()));
  ASSERT_EQ(g.width, 3);
  ASSERT_EQ(g.height, 2);
  EXPECT_DOUBLE_EQ(g.resolution, 0.1);
  EXPECT_EQ(g.origin, Vec2(1.5, -2.0));
  // Top row (y = 1): free, unknown, obstacle; bottom row (y = 0): obstacle, free, free.
  EXPECT_EQ(g.at(0, 1), CellState::Free);
  EXPECT_EQ(g.at(1, 1), CellState::Unknown);
  EXPECT_EQ(g.at(2, 1), CellState::Obstacle);
  EXPECT_EQ(g.at(0, 0), CellState::Obstacle);
  EXPECT_EQ(g.at(1, 0), CellState::Free);
  EXPECT_EQ(g.at(2, 0), CellState::Free);
  EXPECT_NEAR(g.cellCenter(0, 0).x(), 1.55, 1e-12);
  EXPECT_NEAR(g.cellCenter(0, 0).y(), -1.95, 1e-12);
}

TEST_F(ReadMapServer, BinaryPgmWithHeaderCommentsAndSixteenBitSamples) {
  write("a.pgm", "P5\n# made by hand\n3 # width\n2\n# maxval next\n255\n\xfe\xcd\x00\x00\xfe\xfe"s);
  const OccupancyGrid a = readMapServer(write("a.yaml", yaml("a.pgm")));
  write("map.pgm", pgm());
  const OccupancyGrid want = readMapServer(write("map.yaml", yaml()));
  expectSameGrid(a, want);
  // 16-bit big-endian samples, maxval 65535: the same shades scaled.
  std::string raster;
  for (unsigned v : {65278u, 52685u, 0u, 0u, 65278u, 65278u}) raster += static_cast<char>(v >> 8), raster += static_cast<char>(v & 0xff);
  write("w.pgm", "P5 3 2 65535\n" + raster);
  expectSameGrid(readMapServer(write("w.yaml", yaml("w.pgm"))), want);
}

// map_server's rule: p = (255 - v) / 255, occupied when p > occupied_thresh, free when p < free_thresh.
TEST_F(ReadMapServer, ThresholdsNegateAndModes) {
  // v = 89: p = 0.6510 > 0.65 occupied; v = 90: p = 0.6471 unknown; v = 205: p = 0.19608 >= 0.196
  // unknown; v = 206: p = 0.1922 free.
  write("t.pgm", "P2 4 1 255 89 90 205 206");
  const OccupancyGrid g = readMapServer(write("t.yaml", yaml("t.pgm")));
  EXPECT_EQ(g.at(0, 0), CellState::Obstacle);
  EXPECT_EQ(g.at(1, 0), CellState::Unknown);
  EXPECT_EQ(g.at(2, 0), CellState::Unknown);
  EXPECT_EQ(g.at(3, 0), CellState::Free);
  // Exactly at a threshold is neither: maxval 10 makes p = 0.5 exact for v = 5.
  write("e.pgm", "P2 3 1 10 4 5 6");
  std::string ey = yaml("e.pgm");
  ey.replace(ey.find("occupied_thresh: 0.65"), 21, "occupied_thresh: 0.5");
  ey.replace(ey.find("free_thresh: 0.196"), 18, "free_thresh: 0.5");
  const OccupancyGrid e = readMapServer(write("e.yaml", ey));
  EXPECT_EQ(e.at(0, 0), CellState::Obstacle);
  EXPECT_EQ(e.at(1, 0), CellState::Unknown);
  EXPECT_EQ(e.at(2, 0), CellState::Free);
  // negate: p = v / 255, so dark is free and bright is occupied.
  write("n.pgm", "P2 2 1 255 0 255");
  std::string ny = yaml("n.pgm");
  ny.replace(ny.find("negate: 0"), 9, "negate: true");
  const OccupancyGrid n = readMapServer(write("n.yaml", ny));
  EXPECT_EQ(n.at(0, 0), CellState::Free);
  EXPECT_EQ(n.at(1, 0), CellState::Obstacle);
  // Modes: trinary and scale read the same; raw and others are refused naming the line.
  for (const std::string mode : {"trinary", "scale"})
    expectSameGrid(readMapServer(write("m.yaml", yaml("t.pgm", "mode: " + mode + "\n"))), g);
  expectParseError(write("raw.yaml", yaml("t.pgm", "mode: raw\n")), path("raw.yaml"), 7, "raw is not supported");
  expectParseError(write("bad.yaml", yaml("t.pgm", "mode: fancy\n")), path("bad.yaml"), 7, "'fancy'");
}

TEST_F(ReadMapServer, YamlSyntaxVariants) {
  write("my map.pgm", pgm());
  write("map.pgm", pgm());
  const OccupancyGrid want = readMapServer(write("map.yaml", yaml()));
  const std::string variants[] = {
      // Comments, document markers, quoted image, extra keys ignored.
      "---\n# a map\nimage: \"my map.pgm\"  # quoted\nresolution: 0.1\norigin: [ 1.5 , -2 , 0 ]\nnegate: 0\n"
      "occupied_thresh: 0.65\nfree_thresh: 0.196\nextra_key: whatever\n...\n",
      // CRLF line ends, a byte order mark, single quotes, a block sequence, +signs and exponents.
      "\xEF\xBB\xBFimage: 'my map.pgm'\r\nresolution: 1e-1\r\norigin:\r\n  - +1.5\r\n  - -2.0e0\r\n  - 0.0\r\n"
      "negate: false\r\noccupied_thresh: .65\r\nfree_thresh: 0.196\r\n",
  };
  for (const std::string& v : variants) expectSameGrid(readMapServer(write("v.yaml", v)), want);
}

TEST_F(ReadMapServer, RotatedMapIsRefused) {
  write("map.pgm", pgm());
  std::string y = yaml();
  y.replace(y.find("[1.5, -2.0, 0.0]"), 16, "[1.5, -2.0, 0.3]");
  expectParseError(write("map.yaml", y), path("map.yaml"), 3, "yaw 0.3 is not supported");
}

TEST_F(ReadMapServer, YamlErrorsNameTheFileTheLineAndTheKey) {
  write("map.pgm", pgm());
  const std::string f = path("map.yaml");
  for (const std::string key : {"image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh"}) {
    SCOPED_TRACE(key);
    expectParseError(write("map.yaml", yaml("map.pgm", "", key)), f, 0, "missing key '" + key + "'");
  }
  struct Case {
    std::string from, to;  // replace `from` in the good YAML with `to`
    std::size_t line;
    std::string part;
  };
  const std::vector<Case> cases = {
      {"resolution: 0.1", "resolution: abc", 2, "resolution: 'abc' is not a number"},
      {"resolution: 0.1", "resolution: 0.1m", 2, "not a number"},
      {"resolution: 0.1", "resolution: nan", 2, "not a number"},
      {"resolution: 0.1", "resolution: 0", 2, "not a positive"},
      {"resolution: 0.1", "resolution: -0.05", 2, "not a positive"},
      {"resolution: 0.1", "resolution: [0.1]", 2, "expected a single value"},
      {"resolution: 0.1", "resolution:", 2, "empty value"},
      {"origin: [1.5, -2.0, 0.0]", "origin: [1.5, -2.0]", 3, "expected [x, y, yaw]"},
      {"origin: [1.5, -2.0, 0.0]", "origin: 1.5", 3, "expected [x, y, yaw]"},
      {"origin: [1.5, -2.0, 0.0]", "origin: [1.5, x, 0.0]", 3, "'x' is not a number"},
      {"origin: [1.5, -2.0, 0.0]", "origin: [1.5, -2.0, 0.0", 3, "unterminated"},
      {"origin: [1.5, -2.0, 0.0]", "origin: [1.5, , 0.0]", 3, "empty item"},
      {"negate: 0", "negate: maybe", 4, "'maybe' is not 0, 1, true or false"},
      {"occupied_thresh: 0.65", "occupied_thresh: 1.5", 5, "outside [0, 1]"},
      {"free_thresh: 0.196", "free_thresh: -0.1", 6, "outside [0, 1]"},
      {"image: map.pgm", "image: \"map.pgm", 1, "unterminated quoted string"},
      {"image: map.pgm", "image: ''", 1, "empty image file name"},
      {"image: map.pgm", "image: {a: 1}", 1, "nested mapping"},
      {"negate: 0", "negate: 0\nnegate: 1", 5, "duplicate key 'negate' (first on line 4)"},
      {"negate: 0", "negate 0", 4, "expected 'key: value'"},
      {"negate: 0", "negate:0", 4, "expected 'key: value'"},
      // An indented line continues the value above it (YAML's multi-line plain scalar).
      {"negate: 0", "negate: 0\n   stray", 4, "negate: '0 stray' is not 0, 1, true or false"},
      {"negate: 0", "negate: [0", 4, "negate: unterminated '[' sequence"},
      {"negate: 0", "negate: {a: 0", 4, "negate: unterminated '{' mapping"},
      {"image: map.pgm", "image: 'map.pgm", 1, "unterminated quoted string"},
      {"negate: 0", "negate: 0\n- item", 5, "expected 'key: value', got '- item'"},
      {"negate: 0", "negate: 0\n  - item", 4, "negate: '0 - item' is not 0, 1, true or false"},
      {"negate: 0", "negate: &a 0\nfree: *b", 5, "not valid YAML"},
      {"image: map.pgm", "? [a]\n: 1\nimage: map.pgm", 1, "a key must be a name"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.to);
    std::string y = yaml();
    y.replace(y.find(c.from), c.from.size(), c.to);
    expectParseError(write("map.yaml", y), f, c.line, c.part);
  }
  expectParseError(write("empty.yaml", ""), path("empty.yaml"), 0, "empty file");
  expectParseError(path("absent.yaml"), path("absent.yaml"), 0, "no such file");
  fs::create_directories(dir_ / "dir.yaml");
  expectParseError(path("dir.yaml"), path("dir.yaml"), 0, "directory");
  expectParseError(write("bin.yaml", "\x7f" "ELF\x02\x01\x01\x00\x00\x00"s), path("bin.yaml"), 1, "binary data");
  expectParseError(write("big.yaml", yaml() + "# " + std::string(2 << 20, 'x') + "\n"), path("big.yaml"), 0, "larger than");
}

TEST_F(ReadMapServer, ImageErrorsNameTheImage) {
  const std::string y = path("map.yaml"), img = path("map.pgm");
  write("map.yaml", yaml());
  expectParseError(y, y, 1, "'map.pgm': no such file");
  fs::create_directories(dir_ / "map.pgm");
  expectParseError(y, y, 1, "is a directory");
  fs::remove(dir_ / "map.pgm");

  struct Case {
    std::string content;
    std::size_t line;
    std::string part;
  };
  const std::vector<Case> cases = {
      {"", 0, "empty file"},
      {"P6\n3 2\n255\n", 1, "'P6' image, not a PGM"},
      {"GIF89a", 1, "not a PGM image"},
      {"\x89PNG\r\n\x1a\n", 1, "not a PGM image"},
      {"P5x 3 2 255\n", 1, "no whitespace after the magic"},
      {"P5\n", 2, "truncated header: no width"},
      {"P5\n3 2", 2, "truncated header: no maxval"},
      {"P5\n3 two 255\n", 2, "expected the height"},
      {"P5\n3 2 255x", 2, "expected whitespace after the maxval"},
      {"P5\n0 2\n255\n", 3, "width and height must be positive, got 0 x 2"},
      {"P2\n3 0\n255\n", 3, "width and height must be positive, got 3 x 0"},
      {"P5\n100000 100000\n255\n", 3, "more than 2^28 cells"},
      {"P5\n99999999999999999999 1\n255\n", 2, "absurdly large"},
      {"P5\n3 2\n0\n", 3, "maxval 0 is outside 1 .. 65535"},
      {"P5\n3 2\n65536\n", 3, "maxval 65536 is outside"},
      {"P5\n3 2\n255\n\xfe\xcd\x00"s, 0, "truncated pixel data: 3 of 6 bytes"},
      {"P5\n3 2\n65535\n\xfe\xcd\x00\x00\xfe\xfe"s, 0, "truncated pixel data: 6 of 12 bytes"},
      {"P5\n3 2\n100\n\x00\x00\xc8\x00\x00\x00"s, 0, "sample 200 at row 0, column 2 is above maxval 100"},
      {"P2\n3 2\n255\n254 205 0\n0 254\n", 0, "truncated pixel data"},
      {"P2\n3 2\n255\n254 205 0\n0 254 256\n", 5, "sample 256 at row 1, column 2 is above maxval 255"},
      {"P2\n3 2\n255\n254 205 0\n0 x 254\n", 5, "pixel 4: expected a decimal sample, got 'x'"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.content);
    write("map.pgm", c.content);
    expectParseError(y, img, c.line, c.part);
  }
}

// Whatever the bytes, the reader returns a valid grid or throws a ParseError: every prefix of a
// valid map, and random corruption of it.
TEST_F(ReadMapServer, CorruptInputNeverCrashes) {
  writeMapServer(sampleGrid(), path("good.yaml"), "good.pgm");
  std::ifstream yin(path("good.yaml"), std::ios::binary), pin(path("good.pgm"), std::ios::binary);
  const std::string good_yaml((std::istreambuf_iterator<char>(yin)), {}), good_pgm((std::istreambuf_iterator<char>(pin)), {});
  ASSERT_GT(good_pgm.size(), 100u);
  auto attempt = [&](const std::string& y, const std::string& p) {
    write("c.pgm", p);
    std::string yy = y;
    if (const auto at = yy.find("good.pgm"); at != std::string::npos) yy.replace(at, 8, "c.pgm");
    write("c.yaml", yy);
    try {
      readMapServer(path("c.yaml")).validate();
      return true;
    } catch (const ParseError&) {
      return false;
    }
  };
  ASSERT_TRUE(attempt(good_yaml, good_pgm));
  // Every cut through the header, then cuts through the raster every few bytes.
  for (std::size_t n = 0; n < good_pgm.size(); n += n < 64 ? 1 : 37)
    EXPECT_FALSE(attempt(good_yaml, good_pgm.substr(0, n))) << n;
  for (std::size_t n = 0; n < good_yaml.size(); ++n) EXPECT_NO_THROW(attempt(good_yaml.substr(0, n), good_pgm)) << n;
  std::mt19937 rng(5);
  for (int trial = 0; trial < 400; ++trial) {
    std::string y = good_yaml, p = good_pgm;
    std::string& target = trial % 2 ? y : p;
    const std::size_t header = trial % 2 ? target.size() : 16;  // corrupt the PGM header, not only pixels
    for (int k = 0; k < 3; ++k)
      target[std::uniform_int_distribution<std::size_t>(0, header - 1)(rng)] =
          static_cast<char>(std::uniform_int_distribution<int>(0, 255)(rng));
    EXPECT_NO_THROW(attempt(y, p)) << trial;
  }
  // Pure garbage for both.
  std::string junk(4096, '\0');
  for (char& c : junk) c = static_cast<char>(std::uniform_int_distribution<int>(0, 255)(rng));
  write("junk.pgm", junk);
  expectParseError(write("junk.yaml", yaml("junk.pgm")), path("junk.pgm"), 1, "not a PGM image");
  EXPECT_THROW(readMapServer(write("junk2.yaml", junk)), ParseError);
}

}  // namespace
}  // namespace selfloc
