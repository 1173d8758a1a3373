// CARMEN log reader and writer: well-formed logs, every malformed case with its file and line, skip mode,
// plain and gzip round trips, and the real Radish logs of ../shared/datasets when present.
#include "sensors/laser/carmen_log.h"

#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "engine/error.h"

namespace selfloc::laser {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------------
// Helpers

// A fresh directory per test, removed afterwards: fixtures are written by the tests themselves.
class CarmenLogTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("selfloc_carmen_" + std::to_string(::getpid()) + "_" + info->test_suite_name() + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  std::string writeText(const std::string& name, const std::string& text) const {
    const std::string p = path(name);
    std::ofstream out(p, std::ios::binary);
    out << text;
    return p;
  }

  std::string writeGzip(const std::string& name, const std::string& text) const {
    const std::string p = path(name);
    gzFile f = gzopen(p.c_str(), "wb");
    EXPECT_NE(f, nullptr);
    EXPECT_EQ(gzwrite(f, text.data(), static_cast<unsigned>(text.size())), static_cast<int>(text.size()));
    EXPECT_EQ(gzclose(f), Z_OK);
    return p;
  }

  fs::path dir_;
};

std::string readBytes(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// "FLASER n r... x y theta ox oy otheta ts host lts" with a chosen tail.
std::string flaser(const std::vector<std::string>& ranges, const std::string& tail = "1 2 0.5 1.1 2.1 0.6 10.5 pippo 10.5") {
  std::string s = "FLASER " + std::to_string(ranges.size());
  for (const auto& r : ranges) s += " " + r;
  return s + " " + tail;
}

std::string flaser4(double stamp = 10.5) {
  std::ostringstream tail;
  tail << "1 2 0.5 1.1 2.1 0.6 " << stamp << " pippo " << stamp;
  return flaser({"1.5", "2.25", "3", "81.91"}, tail.str());
}

// Expects readCarmenLog to throw ParseError at `line` with `fragment` in the message, naming the file.
void expectParseError(const std::string& p, std::size_t line, const std::string& fragment, ReadOptions opt = {}) {
  try {
    readCarmenLog(p, opt);
    ADD_FAILURE() << "no ParseError for " << p;
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.file(), p);
    EXPECT_NE(std::string(e.what()).find(p + ":" + std::to_string(line) + ":"), std::string::npos) << e.what();
    EXPECT_NE(e.message().find(fragment), std::string::npos) << "message: " << e.message() << "\nexpected: " << fragment;
  }
}

// A log with every feature the writer supports, for round trips.
CarmenLog sampleLog() {
  CarmenLog log;
  log.frontlaser_offset = 0.15;
  log.max_range = 50.0;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> range(0.0, 30.0), coord(-50.0, 50.0), angle(-3.14, 3.14);
  for (int i = 0; i < 12; ++i) {
    LogScan s;
    const std::size_t n = (i % 2 == 0) ? 181 : 180;
    setCarmenFan(s.scan, n);
    for (double& r : s.scan.ranges) r = range(rng);
    s.scan.ranges[0] = 50.0;  // a sentinel
    s.pose = Pose2(coord(rng), coord(rng), angle(rng));
    s.odom = Pose2(coord(rng), coord(rng), angle(rng));
    s.stamp = 1134863807.658934 + 0.25 * i;
    s.scan.stamp = s.stamp;
    log.scans.push_back(s);
  }
  for (int j = 0; j < 30; ++j) {
    OdomReading o;
    o.odom = Pose2(coord(rng), coord(rng), angle(rng));
    o.tv = 0.3;
    o.rv = -0.1;
    o.accel = 0.05;
    o.stamp = 1134863807.658934 + 0.1 * j;  // some equal to scan stamps (every 0.5 s)
    log.odom.push_back(o);
  }
  return log;
}

void expectSameLog(const CarmenLog& a, const CarmenLog& b) {
  ASSERT_EQ(a.scans.size(), b.scans.size());
  for (std::size_t i = 0; i < a.scans.size(); ++i) {
    const LogScan& x = a.scans[i];
    const LogScan& y = b.scans[i];
    ASSERT_EQ(x.scan.size(), y.scan.size()) << i;
    for (std::size_t k = 0; k < x.scan.size(); ++k) EXPECT_NEAR(x.scan.ranges[k], y.scan.ranges[k], 1e-3) << i;
    EXPECT_NEAR(x.pose.x, y.pose.x, 1e-6);
    EXPECT_NEAR(x.pose.y, y.pose.y, 1e-6);
    EXPECT_NEAR(wrapAngle(x.pose.theta - y.pose.theta), 0.0, 1e-6);
    EXPECT_NEAR(x.odom.x, y.odom.x, 1e-6);
    EXPECT_NEAR(x.odom.y, y.odom.y, 1e-6);
    EXPECT_NEAR(wrapAngle(x.odom.theta - y.odom.theta), 0.0, 1e-6);
    EXPECT_NEAR(x.stamp, y.stamp, 1e-6);
    EXPECT_NEAR(x.scan.angle_min, y.scan.angle_min, 1e-12);
    EXPECT_NEAR(x.scan.angle_increment, y.scan.angle_increment, 1e-12);
  }
  ASSERT_EQ(a.odom.size(), b.odom.size());
  for (std::size_t j = 0; j < a.odom.size(); ++j) {
    EXPECT_NEAR(a.odom[j].odom.x, b.odom[j].odom.x, 1e-6);
    EXPECT_NEAR(a.odom[j].odom.y, b.odom[j].odom.y, 1e-6);
    EXPECT_NEAR(wrapAngle(a.odom[j].odom.theta - b.odom[j].odom.theta), 0.0, 1e-6);
    EXPECT_NEAR(a.odom[j].tv, b.odom[j].tv, 1e-6);
    EXPECT_NEAR(a.odom[j].rv, b.odom[j].rv, 1e-6);
    EXPECT_NEAR(a.odom[j].accel, b.odom[j].accel, 1e-6);
    EXPECT_NEAR(a.odom[j].stamp, b.odom[j].stamp, 1e-6);
  }
  EXPECT_NEAR(a.frontlaser_offset, b.frontlaser_offset, 1e-6);
  EXPECT_EQ(a.max_range.has_value(), b.max_range.has_value());
}

// ---------------------------------------------------------------------------------------------------
// Well-formed input

TEST_F(CarmenLogTest, ReadsFlaserOdomAndParam) {
  const std::string p = writeText("a.log",
                                  "# message formats defined: PARAM SYNC ODOM FLASER\n"
                                  "PARAM robot_frontlaser_offset 0.2 nohost 0\n"
                                  "ODOM 0.5 -0.25 0.1 0.3 -0.2 0.01 10.25 pippo 10.25\n" +
                                      flaser4() + "\n");
  const CarmenLog log = readCarmenLog(p);
  EXPECT_EQ(log.path, p);
  ASSERT_EQ(log.scans.size(), 1u);
  const LogScan& s = log.scans[0];
  EXPECT_EQ(s.line, 4u);
  EXPECT_EQ(s.scan.ranges, (std::vector<double>{1.5, 2.25, 3.0, 81.91}));
  EXPECT_DOUBLE_EQ(s.pose.x, 1.0);
  EXPECT_DOUBLE_EQ(s.pose.y, 2.0);
  EXPECT_DOUBLE_EQ(s.pose.theta, 0.5);
  EXPECT_DOUBLE_EQ(s.odom.x, 1.1);
  EXPECT_DOUBLE_EQ(s.odom.y, 2.1);
  EXPECT_DOUBLE_EQ(s.odom.theta, 0.6);
  EXPECT_DOUBLE_EQ(s.stamp, 10.5);
  EXPECT_DOUBLE_EQ(s.scan.stamp, 10.5);
  EXPECT_NEAR(s.scan.angle_min, -std::numbers::pi / 2, 1e-15);
  EXPECT_NEAR(s.scan.angle_increment, std::numbers::pi / 4, 1e-15);  // n = 4 even: pi / n
  EXPECT_DOUBLE_EQ(s.scan.laser_offset.x, 0.2);
  EXPECT_DOUBLE_EQ(s.scan.laser_offset.y, 0.0);
  EXPECT_DOUBLE_EQ(s.scan.laser_offset.theta, 0.0);
  EXPECT_DOUBLE_EQ(log.frontlaser_offset, 0.2);
  EXPECT_FALSE(log.max_range.has_value());
  EXPECT_DOUBLE_EQ(log.largest_range, 81.91);
  EXPECT_DOUBLE_EQ(s.scan.range_min, 0.05);
  EXPECT_DOUBLE_EQ(s.scan.range_max, 40.0);  // min(40, 0.99 * 81.91)
  ASSERT_EQ(log.odom.size(), 1u);
  const OdomReading& o = log.odom[0];
  EXPECT_EQ(o.line, 3u);
  EXPECT_DOUBLE_EQ(o.odom.x, 0.5);
  EXPECT_DOUBLE_EQ(o.odom.y, -0.25);
  EXPECT_DOUBLE_EQ(o.odom.theta, 0.1);
  EXPECT_DOUBLE_EQ(o.tv, 0.3);
  EXPECT_DOUBLE_EQ(o.rv, -0.2);
  EXPECT_DOUBLE_EQ(o.accel, 0.01);
  EXPECT_DOUBLE_EQ(o.stamp, 10.25);
  EXPECT_EQ(log.skipped_lines, 0u);
}

TEST_F(CarmenLogTest, PointUsesTheLogOffset) {
  const std::string p = writeText("a.log", "PARAM robot_frontlaser_offset -0.04 nohost 0\n" +
                                               flaser({"1", "2", "3"}) + "\n");
  const CarmenLog log = readCarmenLog(p);
  const LogScan& s = log.scans[0];
  const Vec2 ahead = s.scan.point(1);  // n = 3: ray 1 looks straight ahead
  EXPECT_NEAR(ahead.x(), 2.0 - 0.04, 1e-12);
  EXPECT_NEAR(ahead.y(), 0.0, 1e-12);
}

TEST_F(CarmenLogTest, RangeMaxUsesTheLargestRangeOfTheWholeLog) {
  // The largest range (20) is on the last line: the first scan's limit must still see it.
  const std::string p = writeText("a.log", flaser({"1", "5", "3"}) + "\n" + flaser({"2", "20", "4"}) + "\n");
  const CarmenLog log = readCarmenLog(p);
  ASSERT_EQ(log.scans.size(), 2u);
  EXPECT_DOUBLE_EQ(log.largest_range, 20.0);
  for (const LogScan& s : log.scans) EXPECT_DOUBLE_EQ(s.scan.range_max, 0.99 * 20.0);
  EXPECT_FALSE(log.scans[1].scan.valid(1));  // the sentinel itself is dropped
  EXPECT_TRUE(log.scans[1].scan.valid(2));

  ReadOptions opt;
  opt.range_min = 1.5;
  opt.range_max = 10.0;
  opt.max_range_fraction = 0.9;
  const CarmenLog custom = readCarmenLog(p, opt);
  EXPECT_DOUBLE_EQ(custom.scans[0].scan.range_max, 10.0);
  EXPECT_DOUBLE_EQ(custom.scans[0].scan.range_min, 1.5);
  EXPECT_FALSE(custom.scans[0].scan.valid(0));
}

TEST_F(CarmenLogTest, RejectsBadOptions) {
  const std::string p = writeText("a.log", flaser4() + "\n");
  ReadOptions opt;
  opt.range_max = 0.01;  // below range_min
  EXPECT_THROW(readCarmenLog(p, opt), InvalidArgument);
  opt = {};
  opt.max_range_fraction = 0.0;
  EXPECT_THROW(readCarmenLog(p, opt), InvalidArgument);
  opt = {};
  opt.range_min = std::nan("");
  EXPECT_THROW(readCarmenLog(p, opt), InvalidArgument);
}

TEST_F(CarmenLogTest, ReadsMaxRangeParams) {
  const std::string a = writeText("a.log", "PARAM robot_front_laser_max 80.99 nohost 0\n" + flaser4() + "\n");
  EXPECT_DOUBLE_EQ(readCarmenLog(a).max_range.value(), 80.99);
  const std::string b = writeText("b.log", "PARAM laser_front_laser_max_range 50 1.0 b21 1.0\n" + flaser4() + "\n");
  EXPECT_DOUBLE_EQ(readCarmenLog(b).max_range.value(), 50.0);
}

TEST_F(CarmenLogTest, IgnoresOtherParamsWhateverTheirValues) {
  const std::string p = writeText("a.log",
                                  "PARAM laser_front_laser_dev /dev/ttyR3 1.0 b21 1.0\n"
                                  "PARAM laser_frontlaser_resolution 1 0.0 nohost 0\n"
                                  "PARAM robot_use_laser on nohost 0\n" +
                                      flaser4() + "\n");
  const CarmenLog log = readCarmenLog(p);
  EXPECT_EQ(log.scans.size(), 1u);
  EXPECT_DOUBLE_EQ(log.frontlaser_offset, 0.0);
}

TEST_F(CarmenLogTest, AcceptsMissingHostAndLoggerTimestamp) {
  const std::string p = writeText("a.log",
                                  flaser({"1", "2"}, "1 2 0.5 1.1 2.1 0.6 10.5") + "\n" +
                                      flaser({"1", "2"}, "1 2 0.5 1.1 2.1 0.6 11.5 host") + "\n" +
                                      flaser({"1", "2"}, "1 2 0.5 1.1 2.1 0.6 12.5 host 12.6") + "\n" +
                                      "ODOM 1 2 3 4 5 6 7\nODOM 1 2 3 4 5 6 8 host\n");
  const CarmenLog log = readCarmenLog(p);
  ASSERT_EQ(log.scans.size(), 3u);
  EXPECT_DOUBLE_EQ(log.scans[0].stamp, 10.5);
  EXPECT_DOUBLE_EQ(log.scans[1].stamp, 11.5);
  EXPECT_DOUBLE_EQ(log.scans[2].stamp, 12.5);
  ASSERT_EQ(log.odom.size(), 2u);
  EXPECT_DOUBLE_EQ(log.odom[1].stamp, 8.0);
}

TEST_F(CarmenLogTest, SkipsCommentsOtherTypesBlankLinesAndHandlesCrLf) {
  const std::string p = writeText("a.log",
                                  "# comment with FLASER in it\r\n"
                                  "#PARAM simulator_num_readings 181 nohost 0\r\n"
                                  "\r\n"
                                  "   \t \r\n"
                                  "NEFF 30\r\n"
                                  "RLASER whatever it holds\r\n"
                                  "TRUEPOS 1 2 3\r\n"
                                  "SYNC\r\n" +
                                      flaser4() + "\r\n" + "\t" + flaser4(11.5));  // no final newline
  const CarmenLog log = readCarmenLog(p);
  ASSERT_EQ(log.scans.size(), 2u);
  EXPECT_EQ(log.scans[0].line, 9u);
  EXPECT_EQ(log.scans[1].line, 10u);
  EXPECT_DOUBLE_EQ(log.scans[1].stamp, 11.5);
  EXPECT_DOUBLE_EQ(log.scans[0].scan.ranges[3], 81.91);
}

TEST_F(CarmenLogTest, ParsesNumberSpellings) {
  const std::string p = writeText("a.log", flaser({".5", "+2", "1e1", "3.0E-1"}, "-1 +2 .5 0 0 0 1.13486e+09 b21 1.13486e+09") + "\n");
  const CarmenLog log = readCarmenLog(p);
  const LogScan& s = log.scans[0];
  EXPECT_EQ(s.scan.ranges, (std::vector<double>{0.5, 2.0, 10.0, 0.3}));
  EXPECT_DOUBLE_EQ(s.pose.x, -1.0);
  EXPECT_DOUBLE_EQ(s.pose.y, 2.0);
  EXPECT_DOUBLE_EQ(s.stamp, 1.13486e9);
}

TEST_F(CarmenLogTest, ReadsLinesLongerThanAnyBuffer) {
  // 100000 rays: about 600 kB on one line, more than the reader's initial buffer.
  std::vector<std::string> ranges(100000, "12.345");
  ranges[99999] = "7.5";
  const std::string text = "# x\n" + flaser(ranges) + "\n" + flaser4() + "\n";
  ReadOptions o;
  o.max_rays = 100000;  // above the default bound (10000), which carmen_log_bounds_test covers
  for (const std::string& p : {writeText("long.log", text), writeGzip("long.log.gz", text)}) {
    const CarmenLog log = readCarmenLog(p, o);
    ASSERT_EQ(log.scans.size(), 2u);
    ASSERT_EQ(log.scans[0].scan.size(), 100000u);
    EXPECT_DOUBLE_EQ(log.scans[0].scan.ranges[99999], 7.5);
    EXPECT_EQ(log.scans[1].line, 3u);
  }
}

TEST_F(CarmenLogTest, GzipAndPlainReadTheSame) {
  const std::string text = "PARAM robot_frontlaser_offset 0.1 nohost 0\nODOM 1 2 3 4 5 6 7 h 7\n" + flaser4() + "\n";
  const CarmenLog plain = readCarmenLog(writeText("a.log", text));
  const CarmenLog gz = readCarmenLog(writeGzip("a.log.gz", text));
  // Detected by content, not by name: a gzip stream called .log reads too.
  const CarmenLog misnamed = readCarmenLog(writeGzip("b.log", text));
  expectSameLog(plain, gz);
  expectSameLog(plain, misnamed);
}

// ---------------------------------------------------------------------------------------------------
// Malformed input: ParseError with the file and the 1-based line

TEST_F(CarmenLogTest, TruncatedFlaserLine) {
  const std::string full = flaser4();
  const std::string p = writeText("a.log", "ODOM 1 2 3 4 5 6 7 h 7\n" + full + "\n" + full.substr(0, 20) + "\n");
  expectParseError(p, 3, "truncated FLASER line");
  const std::string q = writeText("b.log", "FLASER\n");
  expectParseError(q, 1, "truncated FLASER line");
  const std::string r = writeText("c.log", "FLASER 4 1 2 3 4 0 0 0 0 0 pippo 0\n");  // 9 numbers, then the host
  // 4 ranges and a short tail, or 2 ranges and a full tail: the line cannot tell, the reader reads the latter.
  expectParseError(r, 1, "ray count mismatch: n = 4 but the line has 2 ranges");
  const std::string t = writeText("d.log", "FLASER 4 1 2 3 4 0 0 0 pippo 0\n");  // too few for any n
  expectParseError(t, 1, "truncated FLASER line: n = 4 needs 4 ranges, 6 pose values and the ipc timestamp after n, found 7");
}

TEST_F(CarmenLogTest, RayCountMismatch) {
  const std::string tail = " 1 2 0.5 1.1 2.1 0.6 10.5 pippo 10.5";
  const std::string fewer = writeText("a.log", flaser4() + "\nFLASER 5 1 2 3 4" + tail + "\n");
  expectParseError(fewer, 2, "ray count mismatch: n = 5 but the line has 4 ranges");
  const std::string more = writeText("b.log", "FLASER 3 1 2 3 4" + tail + "\n");
  expectParseError(more, 1, "ray count mismatch: n = 3 but the line has 4 ranges");
  const std::string more_no_host = writeText("c.log", "FLASER 3 1 2 3 4 1 2 0.5 1.1 2.1 0.6 10.5\n");
  expectParseError(more_no_host, 1, "ray count mismatch");
}

TEST_F(CarmenLogTest, RayCountNotAnInteger) {
  expectParseError(writeText("a.log", "FLASER 4.5 1 2 3 4 0 0 0 0 0 0 1 h 1\n"), 1, "ray count n is not a non-negative integer");
  expectParseError(writeText("b.log", "FLASER -4 1 2 3 4 0 0 0 0 0 0 1 h 1\n"), 1, "ray count n is not");
  expectParseError(writeText("c.log", "FLASER 99999999999999999999999 1 h 1\n"), 1, "ray count n is not");
  expectParseError(writeText("d.log", "FLASER 1 5 0 0 0 0 0 0 1 h 1\n"), 1, "at least 2 rays");
}

TEST_F(CarmenLogTest, HugeRayCountIsTruncatedNotACrash) {
  // Refused by the max_rays bound before the layout is looked at.
  expectParseError(writeText("a.log", "FLASER 18446744073709551615 1 2 3 0 0 0 0 0 0 1\n"), 1, "max_rays = 10000");
  expectParseError(writeText("b.log", "FLASER 18446744073709551614 1 2 3 0 0 0 0 0 0 1 h 1\n"), 1, "");
}

TEST_F(CarmenLogTest, NanInfiniteAndNegativeRanges) {
  expectParseError(writeText("a.log", flaser4() + "\n" + flaser({"1", "nan", "3"}) + "\n"), 2, "range 2 of 3 is NaN");
  expectParseError(writeText("b.log", flaser({"1", "2", "-nan"}) + "\n"), 1, "range 3 of 3 is NaN");
  expectParseError(writeText("c.log", flaser({"inf", "2", "3"}) + "\n"), 1, "range 1 of 3 is infinite");
  expectParseError(writeText("d.log", flaser({"1", "-infinity", "3"}) + "\n"), 1, "is infinite");
  expectParseError(writeText("e.log", flaser({"1", "2", "-0.5"}) + "\n"), 1, "range 3 of 3 is negative (-0.5)");
}

TEST_F(CarmenLogTest, NonFinitePoseOrStamp) {
  expectParseError(writeText("a.log", flaser({"1", "2"}, "1 nan 0 0 0 0 1 h 1") + "\n"), 1, "y is not finite");
  expectParseError(writeText("b.log", flaser({"1", "2"}, "1 2 0 0 0 0 inf h 1") + "\n"), 1, "ipc timestamp is not finite");
  expectParseError(writeText("c.log", flaser4() + "\nODOM 1 2 nan 4 5 6 7 h 7\n"), 2, "ODOM theta is not finite");
}

TEST_F(CarmenLogTest, NonNumericField) {
  expectParseError(writeText("a.log", flaser({"1", "abc", "3"}) + "\n"), 1, "non-numeric field 'abc' where range 2 of 3 is expected (field 4)");
  expectParseError(writeText("b.log", flaser({"1", "2"}, "1 2 0.5 1,1 2.1 0.6 10.5 pippo 10.5") + "\n"), 1,
                   "'1,1' where odom_x is expected");
  expectParseError(writeText("c.log", flaser({"1", "2"}, "1 2 0.5 1.1 2.1 0.6 t10 pippo 10.5") + "\n"), 1,
                   "where ipc timestamp is expected");
  expectParseError(writeText("d.log", flaser({"1", "2"}, "1 2 0.5 1.1 2.1 0.6 10.5 pippo x") + "\n"), 1,
                   "non-numeric logger timestamp 'x'");
  expectParseError(writeText("e.log", flaser({"1", "2"}, "1 2 0.5 1.1 2.1 0.6 10.5 pippo 1 2") + "\n"), 1,
                   "unexpected extra fields");
  expectParseError(writeText("f.log", flaser4() + "\nODOM 1 2 x 4 5 6 7 h 7\n"), 2, "non-numeric field 'x' where ODOM theta");
}

TEST_F(CarmenLogTest, TruncatedOdomLine) {
  expectParseError(writeText("a.log", flaser4() + "\nODOM 1 2 3 4 5\n"), 2, "truncated ODOM line");
  expectParseError(writeText("b.log", flaser4() + "\nODOM 1 2 3 4 5 6 pippo 7\n"), 2, "found 6");
  expectParseError(writeText("c.log", "ODOM\n" + flaser4() + "\n"), 1, "truncated ODOM line");
}

TEST_F(CarmenLogTest, BadParamValues) {
  expectParseError(writeText("a.log", "PARAM robot_frontlaser_offset abc nohost 0\n" + flaser4() + "\n"), 1,
                   "PARAM robot_frontlaser_offset: value 'abc' is not a finite number");
  expectParseError(writeText("b.log", "PARAM robot_frontlaser_offset\n" + flaser4() + "\n"), 1, "truncated PARAM line");
  expectParseError(writeText("c.log", flaser4() + "\nPARAM robot_front_laser_max nan nohost 0\n"), 2, "not a finite number");
}

TEST_F(CarmenLogTest, EmptyFile) {
  expectParseError(writeText("empty.log", ""), 0, "empty file");
  expectParseError(writeText("blank.log", "\n\n  \r\n\t\n"), 0, "empty file");
  expectParseError(writeGzip("empty.log.gz", ""), 0, "empty file");
  ReadOptions skip;
  skip.skip_bad_lines = true;
  expectParseError(writeText("empty2.log", ""), 0, "empty file", skip);
}

TEST_F(CarmenLogTest, NoFlaserLine) {
  expectParseError(writeText("a.log", "# only odometry\nODOM 1 2 3 4 5 6 7 h 7\nPARAM robot_frontlaser_offset 0 nohost 0\n"), 0,
                   "no FLASER line");
}

TEST_F(CarmenLogTest, BinaryData) {
  std::string nul_line = flaser4();
  nul_line[10] = '\0';
  expectParseError(writeText("a.log", flaser4() + "\n" + nul_line + "\n"), 2, "binary data (control byte 0x00 at column 11)");
  expectParseError(writeText("b.log", "# comment\x01\n" + flaser4() + "\n"), 1, "binary data (control byte 0x01");
  // Random bytes, as from a file that is not a log at all.
  std::mt19937 rng(3);
  std::string junk(4096, '\0');
  for (char& c : junk) c = static_cast<char>(rng() & 0xff);
  junk[0] = 'x';  // not the gzip magic
  expectParseError(writeText("junk.bin", junk), 1, "binary data");
  ReadOptions skip;
  skip.skip_bad_lines = true;
  expectParseError(writeText("junk2.bin", junk), 0, "no valid FLASER line", skip);
}

TEST_F(CarmenLogTest, MissingFileIsIoError) {
  const std::string p = path("does-not-exist.log.gz");
  try {
    readCarmenLog(p);
    ADD_FAILURE() << "no IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
  EXPECT_THROW(readCarmenLog(dir_.string()), IoError);  // a directory
}

TEST_F(CarmenLogTest, TruncatedGzipIsAnError) {
  std::string text;
  for (int i = 0; i < 300; ++i) text += flaser4(10.0 + i) + "\n";
  const std::string whole = readBytes(writeGzip("whole.log.gz", text));
  ASSERT_GT(whole.size(), 100u);
  for (const std::size_t keep : {whole.size() / 2, whole.size() - 4, std::size_t{12}}) {
    const std::string cut = writeText("cut.log.gz", whole.substr(0, keep));
    try {
      readCarmenLog(cut);
      ADD_FAILURE() << "truncated gzip of " << keep << " bytes read without error";
    } catch (const ParseError& e) {
      EXPECT_EQ(e.file(), cut);
      EXPECT_NE(e.message().find("gzip"), std::string::npos) << e.what();
    }
  }
}

TEST_F(CarmenLogTest, CorruptGzipIsAnError) {
  std::string text;
  for (int i = 0; i < 300; ++i) text += flaser4(10.0 + i) + "\n";
  std::string bytes = readBytes(writeGzip("whole.log.gz", text));
  for (std::size_t i = 20; i < bytes.size() - 20; i += 7) bytes[i] = static_cast<char>(bytes[i] ^ 0x5a);
  const std::string p = writeText("corrupt.log.gz", bytes);
  EXPECT_THROW(readCarmenLog(p), ParseError);
  ReadOptions skip;
  skip.skip_bad_lines = true;
  EXPECT_THROW(readCarmenLog(p, skip), ParseError);  // a broken stream cannot be skipped past
}

// ---------------------------------------------------------------------------------------------------
// Skip mode

TEST_F(CarmenLogTest, SkipModeCountsAndRecordsBadLines) {
  const std::string p = writeText("a.log", flaser4() + "\n" +                 // 1 good
                                               flaser({"1", "nan", "3"}) + "\n" +  // 2 bad
                                               "ODOM 1 2 3\n" +                   // 3 bad
                                               flaser4(11.0) + "\n" +             // 4 good
                                               "FLASER 5 1 2\n" +                 // 5 bad
                                               "bin\x02" "ary\n" +                // 6 bad
                                               "ODOM 1 2 3 4 5 6 7 h 7\n" +       // 7 good
                                               flaser4(12.0) + "\n");             // 8 good
  ReadOptions opt;
  opt.skip_bad_lines = true;
  const CarmenLog log = readCarmenLog(p, opt);
  EXPECT_EQ(log.scans.size(), 3u);
  EXPECT_EQ(log.odom.size(), 1u);
  EXPECT_EQ(log.skipped_lines, 4u);
  ASSERT_EQ(log.skipped_messages.size(), 4u);
  EXPECT_EQ(log.skipped_messages[0].rfind(p + ":2: ", 0), 0u) << log.skipped_messages[0];
  EXPECT_EQ(log.skipped_messages[1].rfind(p + ":3: ", 0), 0u) << log.skipped_messages[1];
  EXPECT_EQ(log.skipped_messages[2].rfind(p + ":5: ", 0), 0u) << log.skipped_messages[2];
  EXPECT_EQ(log.skipped_messages[3].rfind(p + ":6: binary data", 0), 0u) << log.skipped_messages[3];
  EXPECT_EQ(log.scans[1].line, 4u);
  EXPECT_EQ(log.scans[2].line, 8u);
  // Without skip mode the same file fails at the first bad line.
  expectParseError(p, 2, "NaN");
}

TEST_F(CarmenLogTest, SkipModeKeepsTheFirstHundredMessages) {
  std::string text = flaser4() + "\n";
  for (int i = 0; i < 250; ++i) text += "ODOM 1 2\n";
  ReadOptions opt;
  opt.skip_bad_lines = true;
  const CarmenLog log = readCarmenLog(writeText("a.log", text), opt);
  EXPECT_EQ(log.skipped_lines, 250u);
  EXPECT_EQ(log.skipped_messages.size(), 100u);
  EXPECT_NE(log.skipped_messages.back().find(":101: "), std::string::npos) << log.skipped_messages.back();
}

TEST_F(CarmenLogTest, SkipModeStillNeedsAFlaserLine) {
  ReadOptions opt;
  opt.skip_bad_lines = true;
  expectParseError(writeText("a.log", flaser({"1", "nan"}) + "\nODOM 1 2 3 4 5 6 7\n"), 0,
                   "no valid FLASER line (1 malformed lines skipped)", opt);
  expectParseError(writeText("b.log", "ODOM 1 2 3 4 5 6 7\n"), 0, "no FLASER line", opt);
}

// ---------------------------------------------------------------------------------------------------
// Writing

TEST_F(CarmenLogTest, RoundTripPlain) {
  const CarmenLog log = sampleLog();
  const std::string p = path("out.log");
  writeCarmenLog(p, log);
  EXPECT_FALSE(fs::exists(p + ".tmp"));
  const CarmenLog back = readCarmenLog(p);
  expectSameLog(log, back);
  EXPECT_DOUBLE_EQ(back.max_range.value(), 50.0);
  EXPECT_DOUBLE_EQ(back.scans[0].scan.laser_offset.x, 0.15);
  const std::string text = readBytes(p);
  EXPECT_EQ(text.rfind("# ", 0), 0u);
  EXPECT_NE(text.find("\nPARAM robot_frontlaser_offset 0.150000 nohost 0\n"), std::string::npos);
  EXPECT_NE(text.find(" selfloc "), std::string::npos);
  EXPECT_NE(text.find("FLASER 181 50.000 "), std::string::npos);
}

TEST_F(CarmenLogTest, RoundTripGzip) {
  const CarmenLog log = sampleLog();
  const std::string p = path("out.log.gz");
  writeCarmenLog(p, log);
  EXPECT_FALSE(fs::exists(p + ".tmp"));
  const std::string bytes = readBytes(p);
  ASSERT_GE(bytes.size(), 2u);
  EXPECT_EQ(static_cast<unsigned char>(bytes[0]), 0x1f);  // gzip magic
  EXPECT_EQ(static_cast<unsigned char>(bytes[1]), 0x8b);
  expectSameLog(log, readCarmenLog(p));
}

TEST_F(CarmenLogTest, WriterInterleavesByStampOdomFirst) {
  CarmenLog log;
  LogScan s;
  setCarmenFan(s.scan, 2);
  s.scan.ranges = {1.0, 2.0};
  for (const double t : {1.0, 2.0}) {
    s.stamp = t;
    log.scans.push_back(s);
  }
  for (const double t : {0.5, 1.0, 1.5, 2.5}) {
    OdomReading o;
    o.stamp = t;
    log.odom.push_back(o);
  }
  const std::string p = path("order.log");
  writeCarmenLog(p, log);
  std::istringstream in(readBytes(p));
  std::string line, order;
  while (std::getline(in, line)) {
    if (line.rfind("ODOM", 0) == 0) order += 'O';
    if (line.rfind("FLASER", 0) == 0) order += 'F';
  }
  EXPECT_EQ(order, "OOFOFO");
  const CarmenLog back = readCarmenLog(p);
  EXPECT_EQ(back.odom.size(), 4u);
  EXPECT_EQ(back.scans[0].line + 1, back.scans[1].line - 1);  // one ODOM line between them
}

TEST_F(CarmenLogTest, WriterWithoutOdomStreamWritesOdomFromScans) {
  CarmenLog log = sampleLog();
  log.odom.clear();
  const std::string p = path("out.log");
  writeCarmenLog(p, log);
  const CarmenLog back = readCarmenLog(p);
  ASSERT_EQ(back.odom.size(), log.scans.size());
  for (std::size_t i = 0; i < log.scans.size(); ++i) {
    EXPECT_NEAR(back.odom[i].odom.x, log.scans[i].odom.x, 1e-6);
    EXPECT_NEAR(back.odom[i].stamp, log.scans[i].stamp, 1e-6);
    EXPECT_LT(back.odom[i].line, back.scans[i].line);
  }
}

TEST_F(CarmenLogTest, WriterRejectsWhatTheReaderWouldReject) {
  const std::string p = path("bad.log");
  CarmenLog log = sampleLog();
  log.scans[3].scan.ranges[5] = std::nan("");
  EXPECT_THROW(writeCarmenLog(p, log), InvalidArgument);
  log = sampleLog();
  log.scans[1].scan.ranges[0] = -1.0;
  EXPECT_THROW(writeCarmenLog(p, log), InvalidArgument);
  log = sampleLog();
  log.scans[0].pose.x = INFINITY;
  EXPECT_THROW(writeCarmenLog(p, log), InvalidArgument);
  log = sampleLog();
  log.scans[0].scan.ranges.resize(1);
  EXPECT_THROW(writeCarmenLog(p, log), InvalidArgument);
  EXPECT_FALSE(fs::exists(p));
  EXPECT_FALSE(fs::exists(p + ".tmp"));
}

TEST_F(CarmenLogTest, WriterReplacesAnExistingFileWhole) {
  const std::string p = writeText("out.log", "old content that is not a log\n");
  writeCarmenLog(p, sampleLog());
  EXPECT_EQ(readCarmenLog(p).scans.size(), 12u);
  EXPECT_EQ(readBytes(p).find("old content"), std::string::npos);
}

TEST_F(CarmenLogTest, WriterToMissingDirectoryIsIoError) {
  const std::string p = path("no/such/dir/out.log");
  try {
    writeCarmenLog(p, sampleLog());
    ADD_FAILURE() << "no IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(p + ".tmp"), std::string::npos) << e.what();
  }
  EXPECT_THROW(writeCarmenLog(path("no/such/dir/out.log.gz"), sampleLog()), IoError);
}

// ---------------------------------------------------------------------------------------------------
// The real Radish logs (../shared/datasets; CI always has them)

std::string datasetPath(const std::string& name) { return std::string(SELFLOC_DATASETS_DIR) + "/" + name; }

// The first FLASER line of a gzip log, read independently of the code under test (zlib + iostreams).
std::vector<std::string> firstFlaserFields(const std::string& p) {
  gzFile f = gzopen(p.c_str(), "rb");
  if (f == nullptr) return {};
  std::string line;
  char buf[4096];
  std::vector<std::string> fields;
  while (gzgets(f, buf, sizeof buf) != nullptr) {
    line += buf;
    if (line.empty() || line.back() != '\n') continue;  // a long line continues in the next gzgets
    if (line.rfind("FLASER ", 0) == 0) {
      std::istringstream in(line);
      for (std::string field; in >> field;) fields.push_back(field);
      break;
    }
    line.clear();
  }
  gzclose(f);
  return fields;
}

struct DatasetExpectation {
  const char* file;
  std::size_t scans;
  std::size_t rays;
  std::size_t odom;
  double largest_range;
  std::optional<double> max_range;
  double offset;
};

void checkDataset(const DatasetExpectation& d) {
  const std::string p = datasetPath(d.file);
  if (!fs::exists(p)) GTEST_SKIP() << "real log " << p << " is absent (set -DSELFLOC_DATASETS=DIR to the Radish logs)";
  const CarmenLog log = readCarmenLog(p);
  ASSERT_EQ(log.scans.size(), d.scans) << p;
  for (const LogScan& s : log.scans) ASSERT_EQ(s.scan.size(), d.rays) << p << " line " << s.line;
  EXPECT_EQ(log.odom.size(), d.odom) << p;
  EXPECT_EQ(log.skipped_lines, 0u);
  EXPECT_DOUBLE_EQ(log.largest_range, d.largest_range) << p;
  EXPECT_EQ(log.max_range.has_value(), d.max_range.has_value()) << p;
  if (d.max_range && log.max_range) {
    EXPECT_DOUBLE_EQ(*log.max_range, *d.max_range) << p;
  }
  EXPECT_DOUBLE_EQ(log.frontlaser_offset, d.offset) << p;
  const double range_max = std::min(40.0, 0.99 * d.largest_range);
  for (const LogScan& s : log.scans) {
    EXPECT_DOUBLE_EQ(s.scan.range_max, range_max);
    EXPECT_DOUBLE_EQ(s.scan.laser_offset.x, d.offset);
  }

  // The first FLASER pose, odometry and first range equal the text of the file.
  const std::vector<std::string> f = firstFlaserFields(p);
  ASSERT_GE(f.size(), d.rays + 9) << p;
  ASSERT_EQ(std::stoul(f[1]), d.rays);
  const LogScan& first = log.scans.front();
  const std::size_t n = d.rays;
  EXPECT_DOUBLE_EQ(first.scan.ranges.front(), std::stod(f[2]));
  EXPECT_DOUBLE_EQ(first.scan.ranges.back(), std::stod(f[1 + n]));
  EXPECT_DOUBLE_EQ(first.pose.x, std::stod(f[2 + n]));
  EXPECT_DOUBLE_EQ(first.pose.y, std::stod(f[3 + n]));
  EXPECT_DOUBLE_EQ(first.pose.theta, wrapAngle(std::stod(f[4 + n])));
  EXPECT_DOUBLE_EQ(first.odom.x, std::stod(f[5 + n]));
  EXPECT_DOUBLE_EQ(first.odom.y, std::stod(f[6 + n]));
  EXPECT_DOUBLE_EQ(first.odom.theta, wrapAngle(std::stod(f[7 + n])));
  EXPECT_DOUBLE_EQ(first.stamp, std::stod(f[8 + n]));
}

TEST(CarmenRealLog, IntelHas910ScansOf180Rays) {
  checkDataset({"intel-corrected.log.gz", 910, 180, 14541, 81.83, std::nullopt, 0.0});
}

TEST(CarmenRealLog, CsailHas406ScansOf361Rays) {
  checkDataset({"csail-corrected.log.gz", 406, 361, 2394, 81.91, 50.0, 0.0});
}

TEST(CarmenRealLog, IntelFirstPoseIsTheFileText) {
  const std::string p = datasetPath("intel-corrected.log.gz");
  if (!fs::exists(p)) GTEST_SKIP() << "real log " << p << " is absent";
  // The first FLASER line of the Intel log ends "0.600266 -0.0320327 -0.354665 ... 32.9068 pippo 32.9068".
  const CarmenLog log = readCarmenLog(p);
  const LogScan& s = log.scans.front();
  EXPECT_DOUBLE_EQ(s.pose.x, 0.600266);
  EXPECT_DOUBLE_EQ(s.pose.y, -0.0320327);
  EXPECT_DOUBLE_EQ(s.pose.theta, -0.354665);
  EXPECT_DOUBLE_EQ(s.stamp, 32.9068);
  EXPECT_DOUBLE_EQ(s.scan.ranges[0], 1.09);
}

TEST(CarmenRealLog, OtherLogsReadWithTheirTableCounts) {
  checkDataset({"aces-corrected.log.gz", 440, 180, 7814, 50.0, std::nullopt, 0.0});
  checkDataset({"fhw-corrected.log.gz", 488, 180, 13935, 51.1, std::nullopt, 0.0});
  checkDataset({"freiburg-101-corrected.log.gz", 292, 360, 4569, 81.91, 80.99, -0.04});
  checkDataset({"orebro-corrected.log.gz", 237, 181, 255, 32.767, std::nullopt, 0.0});  // no PARAM lines
}

TEST(CarmenRealLog, IntelReadsFast) {
  const std::string p = datasetPath("intel-corrected.log.gz");
  if (!fs::exists(p)) GTEST_SKIP() << "real log " << p << " is absent";
  readCarmenLog(p);  // warm the page cache
  double best_ms = 1e9;
  for (int i = 0; i < 5; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const CarmenLog log = readCarmenLog(p);
    const auto t1 = std::chrono::steady_clock::now();
    ASSERT_EQ(log.scans.size(), 910u);
    best_ms = std::min(best_ms, std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  std::cout << "[ timing   ] readCarmenLog(intel-corrected.log.gz): " << best_ms << " ms (best of 5)\n";
  RecordProperty("intel_read_ms", std::to_string(best_ms));
#if defined(NDEBUG) && !defined(__SANITIZE_ADDRESS__)
  // The target is well under 100 ms; the bound is loose because the build machine is shared.
  EXPECT_LT(best_ms, 500.0);
#endif
}

TEST_F(CarmenLogTest, RealLogRoundTrip) {
  const std::string p = datasetPath("csail-corrected.log.gz");
  if (!fs::exists(p)) GTEST_SKIP() << "real log " << p << " is absent";
  const CarmenLog log = readCarmenLog(p);
  const std::string out = path("csail.log.gz");
  writeCarmenLog(out, log);
  const CarmenLog back = readCarmenLog(out);
  expectSameLog(log, back);
  EXPECT_DOUBLE_EQ(back.largest_range, log.largest_range);
}

}  // namespace
}  // namespace selfloc::laser
