// Input bounds of the CARMEN reader (issue #19 items 4 and 5): an endless line, too many rays and gzip
// with trailing junk are ParseErrors naming the file (and line), found quickly.
#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "engine/error.h"
#include "sensors/laser/carmen_log.h"

namespace selfloc::laser {
namespace {

namespace fs = std::filesystem;

class CarmenBounds : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("selfloc_bounds_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) const {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  std::string writeGzip(const std::string& name, const std::string& text) const {
    const std::string p = (dir_ / name).string();
    gzFile f = gzopen(p.c_str(), "wb");
    EXPECT_NE(f, nullptr);
    gzwrite(f, text.data(), static_cast<unsigned>(text.size()));
    gzclose(f);
    return p;
  }
  fs::path dir_;
};

std::string flaser(std::size_t n) {
  std::string s = "FLASER " + std::to_string(n);
  for (std::size_t k = 0; k < n; ++k) s += " 1.5";
  return s + " 1 2 0.5 1.1 2.1 0.6 10.5 host 10.5\n";
}

void expectParseError(const std::string& file, const ReadOptions& o, std::size_t line, const std::string& part) {
  try {
    readCarmenLog(file, o);
    ADD_FAILURE() << "no error; expected '" << part << "'";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), file) << e.what();
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(e.message().find(part), std::string::npos) << e.what();
  }
}

TEST_F(CarmenBounds, LineLongerThanTheBound) {
  ReadOptions o;
  o.max_line_bytes = 4096;
  const std::string ok = flaser(181);  // about 1 kB
  EXPECT_EQ(readCarmenLog(write("ok.log", ok + ok), o).scans.size(), 2u);
  expectParseError(write("long.log", ok + "# " + std::string(5000, 'x') + "\n" + ok), o, 2, "max_line_bytes = 4096");
  expectParseError(write("last.log", ok + std::string(5000, 'x')), o, 2, "max_line_bytes");
  o.skip_bad_lines = true;  // the bound is not a line to skip: nothing after it is read
  expectParseError(write("skip.log", ok + std::string(5000, 'x') + "\n" + ok), o, 2, "max_line_bytes");
}

TEST_F(CarmenBounds, StreamWithoutNewline) {
  // /dev/zero never ends: the error must come at the bound (1 MiB by default), not at allocation failure.
  if (!fs::exists("/dev/zero")) GTEST_SKIP() << "no /dev/zero";
  expectParseError("/dev/zero", ReadOptions{}, 1, "max_line_bytes = 1048576");
}

TEST_F(CarmenBounds, TooManyRays) {
  ReadOptions o;
  o.max_rays = 200;
  EXPECT_EQ(readCarmenLog(write("ok.log", flaser(200)), o).scans.size(), 1u);
  expectParseError(write("many.log", flaser(181) + flaser(201)), o, 2, "max_rays = 200");
  o.skip_bad_lines = true;
  const CarmenLog log = readCarmenLog(write("skip.log", flaser(181) + flaser(201)), o);
  EXPECT_EQ(log.scans.size(), 1u);
  EXPECT_EQ(log.skipped_lines, 1u);
  // The default is well above real scanners.
  EXPECT_EQ(readCarmenLog(write("big.log", flaser(10000))).scans.front().scan.ranges.size(), 10000u);
  ReadOptions bad;
  bad.max_rays = 1;
  EXPECT_THROW(readCarmenLog(write("x.log", flaser(181)), bad), InvalidArgument);
}

TEST_F(CarmenBounds, GzipWithTrailingJunk) {
  const std::string text = flaser(181) + flaser(181);
  const std::string gz = writeGzip("a.log.gz", text);
  EXPECT_EQ(readCarmenLog(gz).scans.size(), 2u);
  std::string bytes;
  {
    std::ifstream in(gz, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  expectParseError(write("junk.log.gz", bytes + "garbage after the stream"), ReadOptions{}, 0, "trailing data");
  expectParseError(write("zeros.log.gz", bytes + std::string(16, '\0')), ReadOptions{}, 0, "trailing data");
  // Two gzip members in a row are one valid stream (as gzip -c a b).
  EXPECT_EQ(readCarmenLog(write("two.log.gz", bytes + bytes)).scans.size(), 4u);
}

}  // namespace
}  // namespace selfloc::laser
