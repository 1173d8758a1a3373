// Protocol P3b on intel (issue 14): `selfloc integrate` of the relation-scan log (raw scans, raw
// odometry, no reference poses), scored by `selfloc evaluate --relations` against the Freiburg
// benchmark's verified relations. Floors sit a little above what was measured (docs/relations.md), so a
// regression fails. Skipped, saying why, when the files or the binary are absent.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "robot/protocols/relations.h"
#include "shared_logs.h"

namespace selfloc {
namespace {

namespace fs = std::filesystem;

const std::string kBinary = std::string(SELFLOC_BIN_DIR) + "/selfloc";

std::string quote(const std::string& s) { return "'" + s + "'"; }

int runQuiet(const std::string& args, const std::string& log) {
  const int status = std::system((quote(kBinary) + " " + args + " >" + quote(log) + " 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(RelationsIntel, IntegratedRelationScanLogWithinFloors) {
  const std::string dir = testing::datasetsDir() + "/relations";
  const std::string log = dir + "/intel-relscans.log.gz", relations = dir + "/intel.relations";
  if (!fs::exists(log) || !fs::exists(relations))
    GTEST_SKIP() << log << " or " << relations << " is absent: this test needs ../shared/datasets/relations";
  if (!fs::exists(kBinary)) GTEST_SKIP() << kBinary << " not built";
  const fs::path tmp = fs::temp_directory_path() / ("selfloc_relations_intel_" + std::to_string(::getpid()));
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  const std::string out = (tmp / "out").string(), json = (tmp / "rel.json").string();
  ASSERT_EQ(runQuiet("integrate " + quote(log) + " --threads 2 --out " + quote(out), (tmp / "integrate.txt").string()), 0)
      << "see " << (tmp / "integrate.txt");
  ASSERT_EQ(runQuiet("evaluate " + quote(out + "/trajectory.tum") + " --relations " + quote(relations) + " --json " +
                         quote(json),
                     (tmp / "evaluate.txt").string()),
            0);
  std::ifstream f(json);
  const nlohmann::json j = nlohmann::json::parse(f);
  // Every relation's scans are in the relation-scan log, and selfloc's trajectory keeps their stamps.
  EXPECT_EQ(j.at("relations"), 2984);
  EXPECT_EQ(j.at("used"), 2984);
  EXPECT_EQ(j.at("skipped"), 0);
  // Measured 2026-12-18 (docs/relations.md): 0.0138 m, 0.0147 m (Cartographer's convention; their
  // published 0.0229, issue 14's target 0.75 of it, 0.0172), 0.207 deg (theirs 0.453).
  EXPECT_LT(j.at("trans_mean_m").get<double>(), 0.017);
  EXPECT_LT(j.at("trans_cartographer_mean_m").get<double>(), 0.0172);
  EXPECT_LT(j.at("rot_mean_deg").get<double>(), 0.30);
  // The same figures from the library on the same trajectory.
  const RelationReport r = evaluateRelations(readTum(out + "/trajectory.tum"), readRelations(relations));
  EXPECT_NEAR(r.trans_m.mean, j.at("trans_mean_m").get<double>(), 1e-9);
  fs::remove_all(tmp);
}

}  // namespace
}  // namespace selfloc
