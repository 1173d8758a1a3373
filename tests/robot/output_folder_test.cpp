// integrate's output set is atomic (issue #19 item 3): killed at any file write or step of the swap,
// the folder is wholly the old set or wholly the new one, and temporaries of killed runs are cleaned.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "engine/error.h"
#include "robot/io/atomic_file.h"
#include "robot/protocols/integration_outputs.h"
#include "temp_dir.h"

namespace selfloc {
namespace {

namespace fs = std::filesystem;

// Every file of a folder by name, with its bytes; report.json without its times (the merge's time
// differs from run to run).
std::map<std::string, std::string> contents(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    std::ifstream in(e.path(), std::ios::binary);
    std::string& bytes = out[e.path().filename().string()];
    if (e.path().filename() != "report.json") {
      bytes.assign(std::istreambuf_iterator<char>(in), {});
      continue;
    }
    for (std::string line; std::getline(in, line);)
      if (line.find("seconds\"") == std::string::npos && line.find("scans_per_s") == std::string::npos)
        bytes += line + "\n";
  }
  return out;
}

// A three-scan corridor at a shift: two runs with different shifts give different bytes in every file.
void writeSet(const std::string& dir, double shift, const std::string& tag) {
  laser::CarmenLog log;
  log.path = "/somewhere/" + tag + ".log";
  IntegrationResult result;
  for (int k = 0; k < 3; ++k) {
    laser::LogScan scan;
    scan.stamp = k + shift;
    scan.pose = Pose2(k + shift, 0.0, 0.0);
    scan.scan.ranges.assign(181, 2.0);
    log.scans.push_back(scan);
    result.poses.push_back(scan.pose);
    PartialMap map;
    map.segments.push_back({{-1, -1}, {3, -1}});
    map.segments.push_back({{3, 1}, {-1, 1}});
    // What the sensor saw free, so that the vote grid (map.pgm, map.png, map.yaml's origin) moves
    // with the shift too.
    map.free_space.angle_min = -1.5;
    map.free_space.angle_increment = 0.1;
    map.free_space.range.assign(31, 1.5f);
    result.maps.push_back(map);
  }
  const IntegrationReport report = reportOf(log, result, false, false);
  writeIntegrationOutputs(log, result, report, dir, {}, {}, {{"config.yaml", "# run " + tag + "\n"}});
}

class OutputFolderTest : public testing::TempDirTest {};

TEST_F(OutputFolderTest, KilledAtEveryStepLeavesTheOldOrTheNewSet) {
  // fork() without re-running the test: the child writes into this test's folder (writing the set
  // starts no thread, so the fork is safe).
  GTEST_FLAG_SET(death_test_style, "fast");
  // Both sets written where the runs write (report.json names its folder).
  const std::string out = path("runs/out");
  writeSet(out, 0.77, "new");
  const auto new_set = contents(out);
  writeSet(out, 0.0, "old");
  const auto old_set = contents(out);
  ASSERT_EQ(old_set.size(), 8u);  // the seven outputs and config.yaml
  for (const auto& [name, bytes] : old_set) EXPECT_NE(bytes, new_set.at(name)) << name;

  int killed = 0, finished_new = 0;
  for (int n = 1; n <= 20; ++n) {
    fs::remove_all(out);
    writeSet(out, 0.0, "old");
    // The child ends at its n-th fail point (status 86) or, past the last one, finishes (status 0).
    EXPECT_EXIT(
        {
          ::setenv("SELFLOC_TEST_FAIL_AT", std::to_string(n).c_str(), 1);
          writeSet(out, 0.77, "new");
          std::_Exit(0);
        },
        [](int status) { return WIFEXITED(status) && (WEXITSTATUS(status) == 86 || WEXITSTATUS(status) == 0); }, "");
    const auto now = contents(out);
    const bool is_old = now == old_set, is_new = now == new_set;
    EXPECT_TRUE(is_old || is_new) << "killed at fail point " << n << ": a mixed or partial set of " << now.size()
                                  << " files";
    killed += is_old;
    finished_new += is_new;
  }
  EXPECT_GE(killed, 8);        // each of the eight file writes at least
  EXPECT_GE(finished_new, 2);  // after the swap (and past the last fail point)
  // The killed runs left temporaries beside the folder; the next run removes them.
  writeSet(out, 0.77, "new");
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(path("runs"))) {
    ++entries;
    EXPECT_EQ(e.path().filename(), "out");
  }
  EXPECT_EQ(entries, 1u);
  EXPECT_EQ(contents(out), new_set);
}

TEST_F(OutputFolderTest, RefusesAFolderWithOtherFiles) {
  // The set replaces the folder whole: a folder of the user's must not vanish.
  fs::create_directories(path("mine"));
  write("mine/notes.txt", "keep me");
  EXPECT_THROW(writeSet(path("mine"), 0.0, "x"), InvalidArgument);
  EXPECT_TRUE(fs::exists(path("mine/notes.txt")));
  EXPECT_THROW(checkOutputFolder(".", {"report.json"}, "--out"), InvalidArgument);
  write("file", "x");
  EXPECT_THROW(checkOutputFolder(path("file"), {"report.json"}, "--out"), InvalidArgument);
  EXPECT_NO_THROW(checkOutputFolder(path("a/b/new"), {"report.json"}, "--out"));  // parents are created
}

TEST_F(OutputFolderTest, OutputFileChecks) {
  EXPECT_NO_THROW(checkOutputFile(path("r.json"), "--json"));
  EXPECT_THROW(checkOutputFile(path("missing/r.json"), "--json"), InvalidArgument);
  EXPECT_THROW(checkOutputFile(dir_.string(), "--json"), InvalidArgument);
  EXPECT_THROW(checkOutputFile("", "--json"), InvalidArgument);
}

}  // namespace
}  // namespace selfloc
