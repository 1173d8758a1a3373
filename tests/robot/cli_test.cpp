// The `selfloc` command line, run as a separate process: help, usage errors, input errors (always
// "selfloc: error: ..." and exit code 1, never a crash), --skip-bad-lines, and each command's outputs.
// Skipped when the binary was not built (SELFLOC_UNIT_TESTS_ONLY builds have no `selfloc`).
#include <gtest/gtest.h>

#include "temp_dir.h"
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

namespace selfloc::test {

// Defined in report_json_test.cpp (same executable).
std::string jsonError(const std::string& text, std::vector<std::string>* top_keys = nullptr,
                      std::vector<std::string>* strings = nullptr);
int pythonJsonCheck(const std::string& text);

namespace {

namespace fs = std::filesystem;

const std::string kBinary = std::string(SELFLOC_BIN_DIR) + "/selfloc";
const std::string kDataDir = SELFLOC_DATA_DIR;
const std::string kOfficeLog = kDataDir + "/office.log";
const std::string kOfficePlan = kDataDir + "/office.plan";

struct Result {
  int exit_code = -1;      // the process's exit status (when it exited)
  bool signaled = false;   // killed by a signal (or the shell reported 128 + signal)
  std::string out, err;
  std::string command;
};

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

bool hasLineStartingWith(const std::string& text, const std::string& prefix) {
  return text.rfind(prefix, 0) == 0 || text.find("\n" + prefix) != std::string::npos;
}

std::string quote(const std::string& s) {
  std::string q = "'";
  for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// One FLASER line with n rays at ranges r, r + 0.1, .., r + 0.6, r, .. (ray 1 reads " 2.1 " for r = 2),
// at reference pose (x, y, theta), with host and logger timestamp.
std::string flaser(std::size_t n, double r, double x, double y, double theta, double stamp) {
  std::ostringstream s;
  s << "FLASER " << n;
  for (std::size_t k = 0; k < n; ++k) s << ' ' << r + 0.1 * static_cast<double>(k % 7);
  s << ' ' << x << ' ' << y << ' ' << theta << ' ' << x << ' ' << y << ' ' << theta << ' ' << stamp
    << " testhost " << stamp << "\n";
  return s.str();
}

// A small valid log: `scans` readings of 11 rays, 0.3 m apart along x.
std::string goodLog(std::size_t scans) {
  std::string t = "# test log\nPARAM robot_frontlaser_offset 0.0 nohost 0\n";
  for (std::size_t k = 0; k < scans; ++k) t += flaser(11, 2.0, 0.3 * static_cast<double>(k), 0.0, 0.0, static_cast<double>(k));
  return t;
}

class Cli : public selfloc::testing::TempDirTest {
 protected:
  void SetUp() override {
    if (!fs::exists(kBinary)) GTEST_SKIP() << kBinary << " not built";
    TempDirTest::SetUp();
  }

  // Runs `selfloc ARGS` (ARGS already shell-quoted where needed), stdout and stderr captured apart.
  Result run(const std::string& args) const {
    Result r;
    const std::string out = path(".stdout"), err = path(".stderr");
    r.command = quote(kBinary) + " " + args;
    const std::string cmd = r.command + " >" + quote(out) + " 2>" + quote(err) + " </dev/null";
    const int status = std::system(cmd.c_str());
    if (status != -1 && WIFEXITED(status)) {
      r.exit_code = WEXITSTATUS(status);
      r.signaled = r.exit_code > 128;  // the shell's report of a child killed by a signal
    } else {
      r.signaled = true;
    }
    r.out = readFile(out);
    r.err = readFile(err);
    fs::remove(out);
    fs::remove(err);
    return r;
  }

  // The command fails cleanly: exit code 1, "selfloc: error: " on stderr with `needle` in the message,
  // nothing else odd ("unexpected" marks an exception that is not a selfloc::Error).
  void expectError(const std::string& args, const std::string& needle) const {
    const Result r = run(args);
    SCOPED_TRACE(r.command);
    EXPECT_FALSE(r.signaled) << "crashed: " << r.err;
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_NE(r.err.find("selfloc: error: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << "expected '" << needle << "' in: " << r.err;
    EXPECT_EQ(r.err.find("unexpected"), std::string::npos) << "not a selfloc::Error: " << r.err;
    // One error, on the last line (a --skip-bad-lines warning may come before it).
    EXPECT_EQ(r.err.find("selfloc: error: "), r.err.rfind("selfloc: error: ")) << r.err;
    EXPECT_TRUE(r.err.ends_with("\n")) << r.err;
    const std::size_t last = r.err.rfind('\n', r.err.size() >= 2 ? r.err.size() - 2 : 0);
    const std::string last_line = r.err.substr(last == std::string::npos ? 0 : last + 1);
    EXPECT_EQ(last_line.rfind("selfloc: error: ", 0), 0u) << "the last line is not the error: " << r.err;
  }

  static bool haveOffice() { return fs::exists(kOfficeLog); }

};

#define SKIP_WITHOUT_OFFICE() \
  if (!haveOffice()) GTEST_SKIP() << kOfficeLog << " not found"

// ---------------------------------------------------------------------------------------------------
// Help and usage

const std::vector<std::string> kCommands = {"match", "segments", "pairs", "simulate", "localize", "relocalize"};

TEST_F(Cli, TopLevelHelpExitsZeroAndListsCommands) {
  for (const std::string flag : {"--help", "-h", "help"}) {
    const Result r = run(flag);
    SCOPED_TRACE(r.command);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("usage: selfloc COMMAND"), std::string::npos) << r.out;
    for (const auto& c : kCommands) EXPECT_NE(r.out.find("  " + c + " "), std::string::npos) << c;
  }
}

TEST_F(Cli, CommandHelpExitsZeroAndPrintsUsage) {
  for (const auto& c : kCommands) {
    for (const std::string flag : {"--help", "-h"}) {
      const Result r = run(c + " " + flag);
      SCOPED_TRACE(r.command);
      EXPECT_EQ(r.exit_code, 0) << r.err;
      EXPECT_EQ(r.out.rfind("usage: selfloc " + c + " ", 0), 0u) << r.out;
      EXPECT_NE(r.out.find("options:"), std::string::npos) << r.out;
      EXPECT_NE(r.out.find("--help"), std::string::npos) << r.out;
      EXPECT_EQ(r.err, "");
    }
  }
  // --help wins over missing positionals.
  const Result r = run("pairs --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--prior none|noisy"), std::string::npos) << r.out;
}

TEST_F(Cli, NoArgumentsIsAnErrorWithUsage) {
  const Result r = run("");
  EXPECT_FALSE(r.signaled);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("usage: selfloc"), std::string::npos) << r.err;
}

TEST_F(Cli, UnknownCommandIsAnError) {
  const Result r = run("frobnicate x y");
  EXPECT_FALSE(r.signaled);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("selfloc: error:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("frobnicate"), std::string::npos) << r.err;
}

// ---------------------------------------------------------------------------------------------------
// Bad input files

TEST_F(Cli, MissingFile) {
  const std::string p = path("does_not_exist.log");
  expectError("segments " + quote(p) + " 0", p);
  expectError("pairs " + quote(p), p);
  expectError("match " + quote(p) + " 0 1", p);
  expectError("simulate " + quote(path("no.plan")) + " " + quote(path("out.log")), "no.plan");
  EXPECT_FALSE(fs::exists(path("out.log")));
}

TEST_F(Cli, DirectoryInsteadOfFile) { expectError("segments " + quote(dir_.string()) + " 0", dir_.string()); }

TEST_F(Cli, EmptyFile) {
  const std::string p = write("empty.log", "");
  expectError("segments " + quote(p) + " 0", p + ":");
  expectError("pairs " + quote(p), p + ":");
}

TEST_F(Cli, FileWithoutScans) {
  const std::string p = write("noscan.log", "# only a comment\nPARAM robot_frontlaser_offset 0.1 nohost 0\n");
  expectError("segments " + quote(p) + " 0", p + ":");
}

TEST_F(Cli, BinaryGarbage) {
  std::string garbage;
  unsigned x = 12345;
  for (int k = 0; k < 5000; ++k) {
    x = x * 1103515245u + 12345u;
    garbage += static_cast<char>((x >> 16) & 0xff);
  }
  garbage[0] = 'G';  // not a gzip magic number: the garbage is read as text
  garbage[10] = '\0';
  const std::string p = write("garbage.log", garbage);
  expectError("segments " + quote(p) + " 0", p + ":");
  expectError("pairs " + quote(p), p + ":");
}

TEST_F(Cli, CorruptGzip) {
  // A gzip header followed by junk.
  std::string bad = "\x1f\x8b\x08";
  bad += std::string(1, '\0');
  bad += "this is not a deflate stream at all, just text after a gzip header";
  const std::string p = write("bad.log.gz", bad);
  expectError("segments " + quote(p) + " 0", p);
}

TEST_F(Cli, TruncatedFlaserLineNamesFileAndLine) {
  // Line 1 comment, lines 2-3 good, line 4 cut off mid-ranges.
  const std::string p = write("trunc.log", "# c\n" + flaser(11, 2.0, 0, 0, 0, 0) + flaser(11, 2.0, 0.3, 0, 0, 1) +
                                               "FLASER 11 2.0 2.0 2.0\n" + flaser(11, 2.0, 0.6, 0, 0, 2));
  expectError("segments " + quote(p) + " 0", p + ":4:");
  expectError("segments " + quote(p) + " 0", "truncated");
}

TEST_F(Cli, TruncatedLastLineWithoutNewline) {
  std::string last = flaser(11, 2.0, 0.3, 0, 0, 1);
  last.resize(last.size() / 2);
  const std::string p = write("trunc_last.log", flaser(11, 2.0, 0, 0, 0, 0) + last);
  expectError("segments " + quote(p) + " 0", p + ":2:");
}

TEST_F(Cli, NegativeRange) {
  std::string bad = flaser(11, 2.0, 0.3, 0, 0, 1);
  bad.replace(bad.find(" 2.1 "), 5, " -2.5 ");
  const std::string p = write("negative.log", flaser(11, 2.0, 0, 0, 0, 0) + bad);
  expectError("segments " + quote(p) + " 0", p + ":2:");
  expectError("segments " + quote(p) + " 0", "negative");
}

TEST_F(Cli, NanRange) {
  std::string bad = flaser(11, 2.0, 0.3, 0, 0, 1);
  bad.replace(bad.find(" 2.1 "), 5, " nan ");
  const std::string p = write("nan.log", flaser(11, 2.0, 0, 0, 0, 0) + bad);
  expectError("segments " + quote(p) + " 0", p + ":2:");
  expectError("segments " + quote(p) + " 0", "NaN");
}

TEST_F(Cli, InfiniteRangeAndPose) {
  std::string bad = flaser(11, 2.0, 0.3, 0, 0, 1);
  bad.replace(bad.find(" 2.1 "), 5, " inf ");
  const std::string p = write("inf.log", flaser(11, 2.0, 0, 0, 0, 0) + bad);
  expectError("segments " + quote(p) + " 0", p + ":2:");
  std::string bad_pose = flaser(11, 2.0, 0.3, 0, 0, 1);
  bad_pose.replace(bad_pose.find(" 0.3 "), 5, " nan ");
  const std::string q = write("nanpose.log", flaser(11, 2.0, 0, 0, 0, 0) + bad_pose);
  expectError("segments " + quote(q) + " 0", q + ":2:");
}

TEST_F(Cli, WrongRayCount) {
  // n says 12, the line has 11 ranges (then the pose, stamp and host).
  std::string fewer = flaser(11, 2.0, 0.3, 0, 0, 1);
  fewer.replace(0, 9, "FLASER 12");
  const std::string p = write("fewer.log", flaser(11, 2.0, 0, 0, 0, 0) + fewer);
  expectError("segments " + quote(p) + " 0", p + ":2:");
  expectError("segments " + quote(p) + " 0", "ray count");
  // n says 10, the line has 11.
  std::string more = flaser(11, 2.0, 0.3, 0, 0, 1);
  more.replace(0, 9, "FLASER 10");
  const std::string q = write("more.log", flaser(11, 2.0, 0, 0, 0, 0) + more);
  expectError("segments " + quote(q) + " 0", q + ":2:");
  // A huge n.
  std::string huge = flaser(11, 2.0, 0.3, 0, 0, 1);
  huge.replace(0, 9, "FLASER 18446744073709551615");
  const std::string h = write("huge.log", flaser(11, 2.0, 0, 0, 0, 0) + huge);
  expectError("segments " + quote(h) + " 0", h + ":2:");
}

TEST_F(Cli, NonNumericField) {
  std::string bad = flaser(11, 2.0, 0.3, 0, 0, 1);
  bad.replace(bad.find(" 2.1 "), 5, " abc ");
  const std::string p = write("word.log", flaser(11, 2.0, 0, 0, 0, 0) + bad);
  expectError("segments " + quote(p) + " 0", p + ":2:");
}

TEST_F(Cli, AllLinesBadEvenWithSkipIsAnError) {
  const std::string p = write("allbad.log", "FLASER 11 1 2\nFLASER 3 x y z\n");
  expectError("segments " + quote(p) + " 0 --skip-bad-lines", p);
}

// ---------------------------------------------------------------------------------------------------
// Bad arguments

TEST_F(Cli, ScanIndexOutOfRange) {
  const std::string p = write("good.log", goodLog(4));
  expectError("segments " + quote(p) + " 4", "out of range");
  expectError("segments " + quote(p) + " 99999999999", "out of range");
  expectError("segments " + quote(p) + " -1", "out of range");
  expectError("match " + quote(p) + " 0 4", "out of range");
  expectError("match " + quote(p) + " 7 1", "out of range");
}

TEST_F(Cli, NonNumericScanIndex) {
  const std::string p = write("good.log", goodLog(4));
  expectError("segments " + quote(p) + " abc", "not a whole number");
  expectError("segments " + quote(p) + " 1.5", "not a whole number");
  expectError("segments " + quote(p) + " ''", "not a whole number");
  expectError("segments " + quote(p) + " 99999999999999999999999", "not a whole number");
  expectError("match " + quote(p) + " 0 x", "not a whole number");
}

TEST_F(Cli, WrongNumberOfArguments) {
  const std::string p = write("good.log", goodLog(4));
  expectError("segments " + quote(p), "argument");
  expectError("match " + quote(p) + " 0", "argument");
  expectError("pairs " + quote(p) + " extra", "argument");
  expectError("pairs", "argument");
}

TEST_F(Cli, UnknownOption) {
  const std::string p = write("good.log", goodLog(4));
  expectError("pairs " + quote(p) + " --bogus", "--bogus");
  expectError("segments " + quote(p) + " 0 --bogus=3", "--bogus");
  expectError("match " + quote(p) + " 0 1 --prior none", "--prior");  // an option of another command
  expectError("pairs " + quote(p) + " --skip-bad-lines=yes", "takes no value");
}

TEST_F(Cli, MissingOptionValue) {
  const std::string p = write("good.log", goodLog(4));
  expectError("pairs " + quote(p) + " --json", "needs a value");
  expectError("pairs " + quote(p) + " --limit", "needs a value");
  expectError("segments " + quote(p) + " 0 --svg", "needs a value");
}

TEST_F(Cli, BadThreads) {
  const std::string p = write("good.log", goodLog(4));
  expectError("pairs " + quote(p) + " --threads -1", "threads");
  expectError("match " + quote(p) + " 0 1 --threads -1", "threads");
  expectError("pairs " + quote(p) + " --threads many", "threads");
  expectError("pairs " + quote(p) + " --threads 4294967297", "threads");  // would wrap to 1 as an int
}

TEST_F(Cli, BadPrior) {
  const std::string p = write("good.log", goodLog(4));
  expectError("pairs " + quote(p) + " --prior bogus", "bogus");
  expectError("pairs " + quote(p) + " --prior=", "prior");
}

TEST_F(Cli, BadMethod) {
  const std::string p = write("good.log", goodLog(4));
  expectError("pairs " + quote(p) + " --method bogus", "bogus");
  expectError("match " + quote(p) + " 0 1 --method bogus", "bogus");
  expectError("pairs " + quote(p) + " --method all+bogus", "bogus");
}

TEST_F(Cli, BadSpacingAndLimit) {
  const std::string p = write("good.log", goodLog(4));
  expectError("pairs " + quote(p) + " --spacing 0", "--spacing");
  expectError("pairs " + quote(p) + " --spacing -1", "--spacing");
  expectError("pairs " + quote(p) + " --spacing nan", "--spacing");
  expectError("pairs " + quote(p) + " --spacing inf", "--spacing");
  expectError("pairs " + quote(p) + " --spacing 1m", "--spacing");
  expectError("pairs " + quote(p) + " --limit -3", "--limit");
  expectError("pairs " + quote(p) + " --limit ten", "--limit");
}

TEST_F(Cli, BadSimulateOptions) {
  const std::string out = path("sim.log");
  expectError("simulate " + quote(kOfficePlan) + " " + quote(out) + " --rays -1", "--rays");
  expectError("simulate " + quote(kOfficePlan) + " " + quote(out) + " --rays 2", "--rays");
  expectError("simulate " + quote(kOfficePlan) + " " + quote(out) + " --rays 99999999999999", "--rays");
  expectError("simulate " + quote(kOfficePlan) + " " + quote(out) + " --passes 0", "--passes");
  expectError("simulate " + quote(kOfficePlan) + " " + quote(out) + " --passes 4294967297", "--passes");
  expectError("simulate " + quote(kOfficePlan) + " " + quote(out) + " --seed -1", "--seed");
  expectError("simulate " + quote(kOfficePlan) + " " + quote(out) + " --closed nosuchdoor", "nosuchdoor");
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".tmp"));
}

TEST_F(Cli, UnwritableOutput) {
  SKIP_WITHOUT_OFFICE();
  const std::string nodir = path("no/such/dir/out.json");
  expectError("pairs " + quote(kOfficeLog) + " --limit 1 --json " + quote(nodir), "no/such/dir");
  expectError("segments " + quote(kOfficeLog) + " 0 --svg " + quote(nodir), "no/such/dir");
  // A directory where the output file should go: the rename fails and the temporary file is removed.
  fs::create_directories(path("taken"));
  expectError("segments " + quote(kOfficeLog) + " 0 --svg " + quote(path("taken")), "taken");
  EXPECT_FALSE(fs::exists(path("taken.tmp")));
}

// ---------------------------------------------------------------------------------------------------
// --skip-bad-lines

TEST_F(Cli, SkipBadLinesSucceedsAndWarnsWithTheCount) {
  std::string bad = flaser(11, 2.0, 0.3, 0, 0, 1);
  bad.replace(bad.find(" 2.1 "), 5, " -1 ");
  const std::string text = goodLog(3) + "FLASER 11 2.0 2.0\n" + bad + goodLog(2);
  const std::string p = write("mixed.log", text);
  // Without the flag: the first bad line (line 6: 2 header lines, 3 good scans) fails the run.
  expectError("segments " + quote(p) + " 0", p + ":6:");

  const Result r = run("segments " + quote(p) + " 0 --skip-bad-lines");
  SCOPED_TRACE(r.command);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("selfloc: warning: skipped 2 malformed line(s)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(p + ":6:"), std::string::npos) << "the first skipped line is named: " << r.err;
  EXPECT_NE(r.out.find("scan 0: 11 rays"), std::string::npos) << r.out;
  // The good scans remain: 3 + 2 = 5, so index 4 exists and 5 does not.
  EXPECT_EQ(run("segments " + quote(p) + " 4 --skip-bad-lines").exit_code, 0);
  expectError("segments " + quote(p) + " 5 --skip-bad-lines", "5 scans");

  // One bad line among good ones: the count is 1.
  const std::string q = write("onebad.log", goodLog(3) + "FLASER 11 2.0 2.0\n" + goodLog(3));
  const Result one = run("segments " + quote(q) + " 5 --skip-bad-lines");
  EXPECT_EQ(one.exit_code, 0) << one.err;
  EXPECT_NE(one.err.find("skipped 1 malformed line(s) of " + q), std::string::npos) << one.err;
}

TEST_F(Cli, GoodLogHasNoWarning) {
  const std::string p = write("good.log", goodLog(4));
  const Result r = run("segments " + quote(p) + " 0 --skip-bad-lines");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
}

// ---------------------------------------------------------------------------------------------------
// Outputs

TEST_F(Cli, PairsWritesValidJsonAndNoTemporaryFile) {
  SKIP_WITHOUT_OFFICE();
  const std::string json = path("pairs.json");
  const Result r = run("pairs " + quote(kOfficeLog) + " --limit 10 --json " + quote(json));
  SCOPED_TRACE(r.command);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("| dataset | prior | method | threads | pairs |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| office | none | "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("wrote " + json), std::string::npos) << r.out;
  ASSERT_TRUE(fs::exists(json));
  EXPECT_FALSE(fs::exists(json + ".tmp"));
  const std::string doc = readFile(json);
  std::vector<std::string> keys;
  ASSERT_EQ(jsonError(doc, &keys), "") << doc;
  for (const char* k : {"dataset", "prior", "method", "threads", "pairs", "correct_rate", "median_trans_err_m",
                        "median_rot_err_deg", "median_trans_err_correct_m", "mean_ms", "median_ms"})
    EXPECT_NE(std::find(keys.begin(), keys.end(), k), keys.end()) << "missing " << k;
  EXPECT_NE(doc.find("\"pairs\": 10"), std::string::npos) << doc;
  EXPECT_NE(doc.find("\"dataset\": \"office\""), std::string::npos);
  const int py = pythonJsonCheck(doc);
  if (py >= 0) {
    EXPECT_EQ(py, 0) << "python3 rejects " << json;
  }
  // Overwriting an existing file works (rename over it).
  const Result again = run("pairs " + quote(kOfficeLog) + " --limit 2 --prior noisy --threads 2 --json=" + quote(json));
  EXPECT_EQ(again.exit_code, 0) << again.err;
  const std::string doc2 = readFile(json);
  EXPECT_EQ(jsonError(doc2), "");
  EXPECT_NE(doc2.find("\"pairs\": 2"), std::string::npos) << doc2;
  EXPECT_NE(doc2.find("\"prior\": \"noisy\""), std::string::npos) << doc2;
  EXPECT_NE(doc2.find("\"threads\": 2"), std::string::npos) << doc2;
  EXPECT_FALSE(fs::exists(json + ".tmp"));
}

TEST_F(Cli, PairsOptionsAreAccepted) {
  SKIP_WITHOUT_OFFICE();
  for (const std::string opts : {"--method all", "--method successive+perpendicular", "--method default",
                                 "--spacing 0.5", "--spacing=2", "--prior noisy", "--threads 0"}) {
    const Result r = run("pairs " + quote(kOfficeLog) + " --limit 3 " + opts);
    SCOPED_TRACE(r.command);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("| office |"), std::string::npos) << r.out;
  }
}

TEST_F(Cli, SegmentsWritesAnSvg) {
  SKIP_WITHOUT_OFFICE();
  const std::string svg = path("seg.svg");
  const Result r = run("segments " + quote(kOfficeLog) + " 5 --svg " + quote(svg));
  SCOPED_TRACE(r.command);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("scan 5: ", 0), 0u) << r.out;
  EXPECT_NE(r.out.find("segments"), std::string::npos);
  EXPECT_NE(r.out.find("wrote " + svg), std::string::npos);
  ASSERT_TRUE(fs::exists(svg));
  EXPECT_FALSE(fs::exists(svg + ".tmp"));
  const std::string doc = readFile(svg);
  EXPECT_EQ(doc.rfind("<?xml", 0), 0u) << doc.substr(0, 80);
  EXPECT_NE(doc.find("<svg"), std::string::npos);
  EXPECT_NE(doc.find("<line"), std::string::npos);
  EXPECT_NE(doc.find("</svg>"), std::string::npos);
}

TEST_F(Cli, MatchPrintsTransformMeasureAndCandidates) {
  SKIP_WITHOUT_OFFICE();
  const Result r = run("match " + quote(kOfficeLog) + " 20 24");
  SCOPED_TRACE(r.command);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* label : {"transform   x=", "measure     ", "candidates  ", "time        ", "reference   x="})
    EXPECT_TRUE(hasLineStartingWith(r.out, label)) << "no line '" << label << "' in:\n" << r.out;
  EXPECT_EQ(r.out.rfind("transform   x=", 0), 0u) << r.out;
  // With a picture, and the same scan twice.
  const std::string svg = path("match.svg");
  const Result s = run("match " + quote(kOfficeLog) + " 20 20 --threads 2 --method all --svg " + quote(svg));
  EXPECT_EQ(s.exit_code, 0) << s.err;
  EXPECT_EQ(readFile(svg).rfind("<?xml", 0), 0u);
  EXPECT_FALSE(fs::exists(svg + ".tmp"));
}

TEST_F(Cli, SimulateWritesALogThatPairsReads) {
  if (!fs::exists(kOfficePlan)) GTEST_SKIP() << kOfficePlan << " not found";
  const std::string out = path("sim.log");
  const Result s = run("simulate " + quote(kOfficePlan) + " " + quote(out));
  SCOPED_TRACE(s.command);
  ASSERT_EQ(s.exit_code, 0) << s.err;
  EXPECT_NE(s.out.find("wrote " + out), std::string::npos) << s.out;
  ASSERT_TRUE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".tmp"));
  const std::string json = path("sim.json");
  const Result p = run("pairs " + quote(out) + " --limit 5 --json " + quote(json));
  ASSERT_EQ(p.exit_code, 0) << p.err;
  EXPECT_NE(p.out.find("| sim | none | "), std::string::npos) << p.out;
  EXPECT_NE(readFile(json).find("\"pairs\": 5"), std::string::npos);
  EXPECT_EQ(p.err.find("warning"), std::string::npos) << p.err;

  // Options, and a gzip output that reads back.
  const std::string gz = path("sim2.log.gz");
  const Result g = run("simulate " + quote(kOfficePlan) + " " + quote(gz) + " --rays 181 --seed 7 --passes 2");
  ASSERT_EQ(g.exit_code, 0) << g.err;
  EXPECT_NE(g.out.find("of 181 rays"), std::string::npos) << g.out;
  const Result seg = run("segments " + quote(gz) + " 3");
  EXPECT_EQ(seg.exit_code, 0) << seg.err;
  EXPECT_NE(seg.out.find("scan 3: 181 rays"), std::string::npos) << seg.out;
}

TEST_F(Cli, RelocalizeRunsP2AndWritesJson) {
  SKIP_WITHOUT_OFFICE();
  const std::string json = path("p2.json");
  const Result r = run("relocalize " + quote(kOfficeLog) + " --limit 6 --scans 3 --threads 2 --json " + quote(json));
  SCOPED_TRACE(r.command);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("| office.log | segments | 3 | 2 | 6 | "), std::string::npos) << r.out;
  const std::string doc = readFile(json);
  std::vector<std::string> keys;
  EXPECT_EQ(jsonError(doc, &keys), "") << doc.substr(0, 200);
  for (const char* k : {"dataset", "queries", "scans_per_query", "correct_rate", "median_trans_err_m",
                        "median_rot_err_deg", "mean_ms", "median_ms", "map_cells"})
    EXPECT_NE(std::find(keys.begin(), keys.end(), k), keys.end()) << k;
  EXPECT_FALSE(fs::exists(json + ".tmp"));
  expectError("relocalize " + quote(kOfficeLog) + " --scans 2", "--scans must be 1 or 3");
  expectError("relocalize " + quote(kOfficeLog) + " --map pgm", "unknown map source 'pgm'");
  expectError("relocalize " + quote(kOfficeLog) + " --decide votes", "unknown decision 'votes'");
  // The paper's decision by eq. 12: reported as such, and it still places the office's scans.
  const Result e = run("relocalize " + quote(kOfficeLog) + " --limit 6 --decide eq12 --json " + quote(json));
  ASSERT_EQ(e.exit_code, 0) << e.err;
  const std::string eq12 = readFile(json);
  EXPECT_NE(eq12.find("\"decide\": \"eq12\""), std::string::npos) << eq12.substr(0, 300);
  EXPECT_NE(doc.find("\"decide\": \"likelihood\""), std::string::npos) << doc.substr(0, 300);
}

TEST_F(Cli, LocalizeInASegmentMapAndInAMapServerMap) {
  SKIP_WITHOUT_OFFICE();
  const std::string out = path("office");
  const Result i = run("integrate " + quote(kOfficeLog) + " --out " + quote(out));
  ASSERT_EQ(i.exit_code, 0) << i.err;
  for (const std::string& map : {out + "/segments.txt", out + "/map.yaml"}) {
    const std::string json = path("loc.json"), svg = path("loc.svg");
    const Result r = run("localize " + quote(map) + " " + quote(kOfficeLog) + " 41 --with 39,37 --json " +
                         quote(json) + " --svg " + quote(svg));
    SCOPED_TRACE(r.command);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    for (const char* label : {"pose        x=", "score       ", "runner-up   x=", "confidence  ", "time        "})
      EXPECT_TRUE(hasLineStartingWith(r.out, label)) << "no line '" << label << "' in:\n" << r.out;
    EXPECT_EQ(jsonError(readFile(json)), "");
    EXPECT_EQ(readFile(svg).rfind("<?xml", 0), 0u);
  }
}

TEST_F(Cli, LocalizeBadMapsAreClearErrors) {
  SKIP_WITHOUT_OFFICE();
  const std::string log = quote(kOfficeLog);
  expectError("localize " + quote(path("missing.txt")) + " " + log + " 3", "missing.txt");
  const std::string garbage = path("garbage.txt");
  std::ofstream(garbage, std::ios::binary) << std::string("\x7f\x45\x4c\x46\x02\x01\x00\xff", 8);
  expectError("localize " + quote(garbage) + " " + log + " 3", "garbage.txt:");
  const std::string yaml = path("bad.yaml");
  std::ofstream(yaml) << "image: map.pgm\nresolution: 0.05\n";  // no origin
  expectError("localize " + quote(yaml) + " " + log + " 3", "origin");
  const std::string pgm_yaml = path("trunc.yaml");
  std::ofstream(pgm_yaml) << "image: trunc.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                             "occupied_thresh: 0.65\nfree_thresh: 0.196\n";
  std::ofstream(path("trunc.pgm"), std::ios::binary) << "P5\n100 100\n255\n" << std::string(50, '\0');
  expectError("localize " + quote(pgm_yaml) + " " + log + " 3", "trunc.pgm");
  // Parallel walls never meet: a map with no corner.
  const std::string corridor = path("corridor.txt");
  std::ofstream(corridor) << "# selfloc segment map v1\n0 0 10 0\n10 2 0 2\n";
  expectError("localize " + quote(corridor) + " " + log + " 3", "no corner");
}

}  // namespace
}  // namespace selfloc::test
