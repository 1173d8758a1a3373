// Protocol P3b (robot/protocols/relations.h): the relation errors on a case computed by hand, exact
// stamp matching and skipping, the scan map onto the raw clock, bad files as clear errors, and
// `selfloc evaluate --relations` (the binary; skipped when it was not built).
#include "robot/protocols/relations.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "temp_dir.h"

namespace selfloc {
namespace {

using testing::TempDirTest;
constexpr double kPi = std::numbers::pi;
double deg(double d) { return d * kPi / 180.0; }

// ---- one relation, by hand ----

// Pure translation error. P1 = (1, 2, 90 deg), P2 = (1, 4, 90 deg): the robot moved 2 m along its own
// x axis, so Delta = P1^-1 P2 = (2, 0, 0). D = (2, 0.1, 0): t(Delta) - t(D) = (0, -0.1), 0.1 m; D^-1 =
// (-2, -0.1, 0), Delta D^-1 = (0, -0.1, 0), also 0.1 m; no rotation error.
TEST(RelationError, TranslationOnly) {
  const RelationError e = relationError(Pose2(1, 2, deg(90)), Pose2(1, 4, deg(90)), Pose2(2, 0.1, 0));
  EXPECT_NEAR(e.trans_m, 0.1, 1e-12);
  EXPECT_NEAR(e.trans_cartographer_m, 0.1, 1e-12);
  EXPECT_NEAR(e.rot_rad, 0.0, 1e-12);
}

// Pure rotation error over a 2 m relation: Delta = (2, 0, 0), D = (2, 0, 0.1 rad). The benchmark's
// translational error is 0. D^-1 = (-2 cos 0.1, 2 sin 0.1, -0.1), so Delta D^-1 = (2 - 2 cos 0.1,
// 2 sin 0.1, -0.1), of length 2 sqrt(2 - 2 cos 0.1) = 4 sin 0.05 = 0.199916677082713 m: the chord the
// rotation error sweeps at the relation's length (Cartographer's convention adds it).
TEST(RelationError, RotationOnlyAddsTheChordInCartographersConvention) {
  const RelationError e = relationError(Pose2(0, 0, 0), Pose2(2, 0, 0), Pose2(2, 0, 0.1));
  EXPECT_NEAR(e.trans_m, 0.0, 1e-12);
  EXPECT_NEAR(e.trans_cartographer_m, 0.199916677082713, 1e-12);
  EXPECT_NEAR(e.rot_rad, 0.1, 1e-12);
}

// Across the +-180 deg seam: P1 = (0, 0, 179 deg), P2 = P1 * (1, 0, 2 deg) = (cos 179, sin 179, -179
// deg). Delta = (1, 0, 2 deg) and D = (1, 0, 0): the rotation error is 2 deg (not 358), the benchmark's
// translational error 0, Cartographer's |(1 - cos 2, -sin 2)| = 2 sin 1 deg = 0.0349048128745655 m.
TEST(RelationError, AngleWrapsAcrossTheSeam) {
  const Pose2 p1(0, 0, deg(179));
  const Pose2 p2(std::cos(deg(179)), std::sin(deg(179)), deg(-179));
  const RelationError e = relationError(p1, p2, Pose2(1, 0, 0));
  EXPECT_NEAR(e.trans_m, 0.0, 1e-12);
  EXPECT_NEAR(e.trans_cartographer_m, 0.0349048128745655, 1e-12);
  EXPECT_NEAR(e.rot_rad, deg(2), 1e-12);
}

TEST(Moments, MeanAndSampleStd) {
  // {1, 2, 4}: mean 7/3; squared deviations 16/9, 1/9, 25/9 sum to 42/9, / (n - 1) = 7/3.
  const Moments m = momentsOf({1, 2, 4});
  EXPECT_NEAR(m.mean, 7.0 / 3.0, 1e-12);
  EXPECT_NEAR(m.std, std::sqrt(7.0 / 3.0), 1e-12);
  EXPECT_TRUE(std::isnan(momentsOf({}).mean));
  EXPECT_EQ(momentsOf({5}).mean, 5.0);
  EXPECT_TRUE(std::isnan(momentsOf({5}).std));
}

// ---- a trajectory against relations ----

// Stamps on the raw clock's scale (1e9 s), where a double resolves about 0.1 us.
constexpr double kT0 = 976052905.0;

// The three hand cases above as one trajectory: poses at kT0 + 0..5 s.
Trajectory handTrajectory() {
  return {{kT0 + 0, Pose2(1, 2, deg(90))},
          {kT0 + 1, Pose2(1, 4, deg(90))},
          {kT0 + 2, Pose2(0, 0, 0)},
          {kT0 + 3, Pose2(2, 0, 0)},
          {kT0 + 4, Pose2(0, 0, deg(179))},
          {kT0 + 5, Pose2(std::cos(deg(179)), std::sin(deg(179)), deg(-179))}};
}

TEST(EvaluateRelations, HandCaseStatisticsAndSkips) {
  const std::vector<Relation> relations{
      {kT0 + 0, kT0 + 1, Pose2(2, 0.1, 0), 1},
      {kT0 + 2 + 15e-6, kT0 + 3 - 15e-6, Pose2(2, 0, 0.1), 2},  // 15 us off: within 20 us, used
      {kT0 + 4, kT0 + 5, Pose2(1, 0, 0), 3},
      {kT0 + 1, kT0 + 2.5, Pose2(1, 0, 0), 4},         // no pose at kT0 + 2.5: skipped, not interpolated
      {kT0 + 3 + 25e-6, kT0 + 4, Pose2(1, 0, 0), 5},   // 25 us off: skipped
      {kT0 + 9, kT0 + 10, Pose2(1, 0, 0), 6},          // both stamps missing
  };
  const RelationReport r = evaluateRelations(handTrajectory(), relations);
  EXPECT_EQ(r.relations, 6u);
  EXPECT_EQ(r.used, 3u);
  EXPECT_EQ(r.skipped, 3u);
  EXPECT_EQ(r.missing_stamps, 4u);  // kT0 + 2.5, kT0 + 3 + 25 us, kT0 + 9, kT0 + 10
  ASSERT_EQ(r.per_relation.size(), 3u);
  EXPECT_EQ(r.per_relation[0].relation, 0u);
  EXPECT_EQ(r.per_relation[1].relation, 1u);
  EXPECT_EQ(r.per_relation[2].relation, 2u);
  // Benchmark translational errors {0.1, 0, 0}: mean 0.1/3 = 0.0333333; deviations 0.0666667,
  // -0.0333333, -0.0333333, squares sum 0.00666667, / 2 = 0.00333333, std 0.0577350.
  EXPECT_NEAR(r.trans_m.mean, 0.1 / 3, 1e-9);
  EXPECT_NEAR(r.trans_m.std, 0.0577350269189626, 1e-9);
  // Cartographer's {0.1, 0.199916677, 0.034904813}: mean 0.334821490 / 3 = 0.111607163.
  EXPECT_NEAR(r.trans_cartographer_m.mean, 0.111607163319093, 1e-9);
  // Rotational {0, 0.1 rad = 5.729578 deg, 2 deg}: mean 7.729578 / 3 = 2.576526 deg.
  EXPECT_NEAR(r.rot_deg.mean, (5.72957795130823 + 2.0) / 3, 1e-7);
  // Squared: translational {0.01, 0, 0} mean 0.00333333 m^2; rotational {0, 32.8281, 4} / 3 = 12.2760.
  EXPECT_NEAR(r.trans_sq_m2.mean, 0.01 / 3, 1e-12);
  EXPECT_NEAR(r.rot_sq_deg2.mean, (32.8280635001174 + 4.0) / 3, 1e-6);
  EXPECT_NEAR(r.trans_max_m, 0.1, 1e-12);
  EXPECT_NEAR(r.rot_max_deg, 5.72957795130823, 1e-9);
}

TEST(EvaluateRelations, NothingMatchedGivesNaNNotACrash) {
  const RelationReport r = evaluateRelations(handTrajectory(), {{kT0 + 0.5, kT0 + 1.5, Pose2(), 1}});
  EXPECT_EQ(r.used, 0u);
  EXPECT_EQ(r.skipped, 1u);
  EXPECT_TRUE(std::isnan(r.trans_m.mean));
  EXPECT_TRUE(std::isnan(r.rot_max_deg));
}

// Two poses 30 us apart, both within 20 us of the stamps below: each stamp takes the pose it is
// nearest to.
TEST(EvaluateRelations, NearestOfTwoCloseScans) {
  const Trajectory t{{kT0, Pose2(0, 0, 0)}, {kT0 + 30e-6, Pose2(5, 0, 0)}, {kT0 + 1, Pose2(1, 0, 0)}};
  const RelationReport a = evaluateRelations(t, {{kT0 + 14e-6, kT0 + 1, Pose2(1, 0, 0), 1}});
  ASSERT_EQ(a.used, 1u);
  EXPECT_NEAR(a.trans_m.mean, 0.0, 1e-12);  // from the first pose
  const RelationReport b = evaluateRelations(t, {{kT0 + 16e-6, kT0 + 1, Pose2(-4, 0, 0), 1}});
  ASSERT_EQ(b.used, 1u);
  EXPECT_NEAR(b.trans_m.mean, 0.0, 1e-12);  // from the second pose
}

TEST(EvaluateRelations, BadOptionsAndUnorderedTrajectoryAreErrors) {
  RelationOptions o;
  o.stamp_tolerance_s = -1;
  EXPECT_THROW(evaluateRelations(handTrajectory(), {}, o), InvalidArgument);
  o.stamp_tolerance_s = std::nan("");
  EXPECT_THROW(o.validate(), InvalidArgument);
  Trajectory t = handTrajectory();
  std::swap(t[1], t[2]);
  EXPECT_THROW(evaluateRelations(t, {}), InvalidArgument);
}

// ---- scan map ----

std::vector<ScanMapRow> rows(const std::vector<std::pair<double, double>>& corrected_raw) {
  std::vector<ScanMapRow> out;
  for (std::size_t k = 0; k < corrected_raw.size(); ++k)
    out.push_back({k, corrected_raw[k].first, corrected_raw[k].second, 10 * k, k + 4});
  return out;
}

TEST(ToRawClock, ByCorrectedStampsWhenTheyIncrease) {
  const auto map = rows({{32.9068, kT0 + 0.5}, {35.1051, kT0 + 0.2}, {36.0, kT0 + 3}});
  const Trajectory t{{32.9068, Pose2(1, 0, 0)}, {35.1051, Pose2(2, 0, 0)}, {40.0, Pose2(3, 0, 0)}};
  const RawClockTrajectory r = toRawClock(t, map);
  EXPECT_FALSE(r.by_index);
  EXPECT_EQ(r.unmapped, 1u);  // 40.0 is no row's
  ASSERT_EQ(r.trajectory.size(), 2u);
  // Sorted by raw stamp (intel's raw clock steps back a few times within the log).
  EXPECT_EQ(r.trajectory[0].stamp, kT0 + 0.2);
  EXPECT_EQ(r.trajectory[0].pose.x, 2.0);
  EXPECT_EQ(r.trajectory[1].stamp, kT0 + 0.5);
  EXPECT_EQ(r.trajectory[1].pose.x, 1.0);
}

TEST(ToRawClock, ByScanIndexWhenCorrectedStampsRepeat) {
  const auto map = rows({{1.13486e9, kT0}, {1.13486e9, kT0 + 1}, {1.13486e9, kT0 + 2}});
  const Trajectory t{{0, Pose2(1, 0, 0)}, {2, Pose2(3, 0, 0)}, {2.5, Pose2()}, {7, Pose2()}};
  const RawClockTrajectory r = toRawClock(t, map);
  EXPECT_TRUE(r.by_index);
  EXPECT_EQ(r.unmapped, 2u);  // 2.5 is not an index, 7 is past the map
  ASSERT_EQ(r.trajectory.size(), 2u);
  EXPECT_EQ(r.trajectory[1].stamp, kT0 + 2);
  EXPECT_EQ(r.trajectory[1].pose.x, 3.0);
  EXPECT_THROW(toRawClock(t, {}), InvalidArgument);
}

// ---- files ----

class RelationFiles : public TempDirTest {};

template <typename F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST_F(RelationFiles, ReadsRelationsAndScanMap) {
  const std::string rel = write("a.relations",
                                "# comment\n\n976052905.167303 976052911.885496 -0.056990 -0.128430 0.000000 "
                                "0.000000 0.000000 -1.682210\n1.5\t2.5 1 2 0 0 0 0.5\n");
  const std::vector<Relation> r = readRelations(rel);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].t1, 976052905.167303);
  EXPECT_EQ(r[0].t2, 976052911.885496);
  EXPECT_EQ(r[0].D.x, -0.05699);
  EXPECT_EQ(r[0].D.theta, -1.68221);
  EXPECT_EQ(r[0].line, 3u);
  EXPECT_EQ(r[1].D.y, 2.0);
  const std::string map = write("a.scanmap", "# a\n# b\n# c\n0 32.9068 976052890.244111 169\n1 1.13486e+09 "
                                             "976052892.442400 178\n");
  const std::vector<ScanMapRow> m = readScanMap(map);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[1].corrected_stamp, 1.13486e9);
  EXPECT_EQ(m[1].raw_stamp, 976052892.4424);
  EXPECT_EQ(m[1].raw_scan_index, 178u);
}

TEST_F(RelationFiles, BadFilesAreErrorsNamingFileAndLine) {
  const auto rel = [&](const std::string& text) {
    const std::string p = write("bad.relations", text);
    return errorOf([&] { readRelations(p); });
  };
  const std::string p = path("bad.relations");
  const std::string good = "1 2 0 0 0 0 0 0\n";
  EXPECT_EQ(rel(good + "1 2 0 0 0 0 0\n"), p + ":2: expected 8 fields (t1 t2 x y z roll pitch yaw), got 7");
  EXPECT_EQ(rel(good + "1 2 0 abc 0 0 0 0\n"), p + ":2: y 'abc' is not a number");
  EXPECT_EQ(rel("1 2 0 0 0 0 0 nan\n"), p + ":1: yaw 'nan' is not finite");
  EXPECT_EQ(rel("1 2 0 0 0 0.1 0 0\n"), p + ":1: not a planar relation: roll = 0.1 (must be 0)");
  EXPECT_EQ(rel("3 3 0 0 0 0 0 0\n"), p + ":1: t1 and t2 are the same stamp (3)");
  EXPECT_EQ(rel("# only a comment\n"), p + ":0: no relations (an empty relations file)");
  EXPECT_EQ(rel(""), p + ":0: no relations (an empty relations file)");
  EXPECT_THROW(readRelations(path("missing.relations")), IoError);
  EXPECT_NE(errorOf([&] { readRelations(path("missing.relations")); }).find(path("missing.relations")),
            std::string::npos);
  EXPECT_THROW(readRelations(dir_.string()), IoError);

  const auto map = [&](const std::string& text) {
    const std::string q = write("bad.scanmap", text);
    return errorOf([&] { readScanMap(q); });
  };
  const std::string q = path("bad.scanmap");
  EXPECT_EQ(map("0 1 2\n"), q + ":1: expected 4 fields (index corrected_log_timestamp raw_ipc_timestamp "
                               "raw_scan_index), got 3");
  EXPECT_EQ(map("0 1 2 3\n2 1 3 4\n"), q + ":2: index 2 out of order (expected 1)");
  EXPECT_EQ(map("-1 1 2 3\n"), q + ":1: index '-1' is not a whole number >= 0");
  EXPECT_EQ(map("0 1 2 3.5\n"), q + ":1: raw_scan_index '3.5' is not a whole number >= 0");
  EXPECT_EQ(map("0 1 2 3\n1 2 2 4\n"), q + ":2: raw_ipc_timestamp 2 appears on an earlier row too");
  EXPECT_EQ(map("# c\n"), q + ":0: no rows (an empty scan map)");
  EXPECT_THROW(readScanMap(path("missing.scanmap")), IoError);
}

// ---- the command ----

const std::string kBinary = std::string(SELFLOC_BIN_DIR) + "/selfloc";

class RelationsCli : public TempDirTest {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(kBinary)) GTEST_SKIP() << kBinary << " not built";
    TempDirTest::SetUp();
  }
  static std::string quote(const std::string& s) { return "'" + s + "'"; }
  // Runs the binary; returns the exit code, stdout in *out, stderr in *err.
  int run(const std::string& args, std::string* out, std::string* err) const {
    const std::string o = path(".out"), e = path(".err");
    const int status = std::system((quote(kBinary) + " " + args + " >" + quote(o) + " 2>" + quote(e)).c_str());
    const auto slurp = [](const std::string& p) {
      std::ifstream f(p);
      std::stringstream s;
      s << f.rdbuf();
      return s.str();
    };
    *out = slurp(o);
    *err = slurp(e);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  std::string handTum() const {
    writeTum(handTrajectory(), path("hand.tum"));
    return path("hand.tum");
  }
};

TEST_F(RelationsCli, EvaluateRelationsWritesTheFiguresAsJson) {
  const std::string rel = write("hand.relations",
                                "976052905.000000 976052906.000000 2 0.1 0 0 0 0\n"
                                "976052907.000015 976052907.999985 2 0 0 0 0 0.1\n"
                                "976052909.000000 976052910.000000 1 0 0 0 0 0\n"
                                "976052906.000000 976052907.500000 1 0 0 0 0 0\n");
  std::string out, err;
  ASSERT_EQ(run("evaluate " + quote(handTum()) + " --relations " + quote(rel) + " --json " + quote(path("r.json")),
                &out, &err),
            0)
      << err;
  EXPECT_NE(out.find("relations   3 of 4 used (1 skipped"), std::string::npos) << out;
  std::ifstream f(path("r.json"));
  const nlohmann::json j = nlohmann::json::parse(f);
  EXPECT_EQ(j.at("relations"), 4);
  EXPECT_EQ(j.at("used"), 3);
  EXPECT_EQ(j.at("skipped"), 1);
  // The hand case through a TUM file (6 decimals: quaternions resolve about 1e-4 deg).
  EXPECT_NEAR(j.at("trans_mean_m").get<double>(), 0.1 / 3, 1e-5);
  EXPECT_NEAR(j.at("trans_std_m").get<double>(), 0.0577350269189626, 1e-5);
  EXPECT_NEAR(j.at("trans_cartographer_mean_m").get<double>(), 0.111607163319093, 1e-5);
  EXPECT_NEAR(j.at("rot_mean_deg").get<double>(), (5.72957795130823 + 2.0) / 3, 1e-3);
  EXPECT_TRUE(j.contains("rot_std_deg"));
  EXPECT_FALSE(std::filesystem::exists(path("r.json.tmp")));
}

// A trajectory of a "corrected" log (stamps = scan indices, as selfloc writes them when the log's
// stamps repeat) scored through its scan map.
TEST_F(RelationsCli, EvaluateThroughAScanMap) {
  Trajectory t = handTrajectory();
  for (std::size_t k = 0; k < t.size(); ++k) t[k].stamp = static_cast<double>(k);
  writeTum(t, path("idx.tum"));
  std::string map = "# scan map\n";
  for (int k = 0; k < 6; ++k)
    map += std::to_string(k) + " 1.13486e+09 " + std::to_string(976052905 + k) + ".000000 " + std::to_string(3 * k) + "\n";
  write("m.scanmap", map);
  const std::string rel = write("m.relations", "976052905.000000 976052906.000000 2 0.1 0 0 0 0\n");
  std::string out, err;
  ASSERT_EQ(run("evaluate " + quote(path("idx.tum")) + " --relations " + quote(rel) + " --scanmap " +
                    quote(path("m.scanmap")),
                &out, &err),
            0)
      << err;
  EXPECT_NE(out.find("6 of 6 poses put on the raw clock"), std::string::npos) << out;
  EXPECT_NE(out.find("scan indices"), std::string::npos) << out;
  EXPECT_NE(out.find("relations   1 of 1 used"), std::string::npos) << out;
  EXPECT_NE(out.find("trans       0.1000 +- "), std::string::npos) << out;
}

TEST_F(RelationsCli, BadArgumentsAreErrors) {
  const std::string tum = handTum();
  std::string out, err;
  write("bad.relations", "1 2 3\n");
  EXPECT_EQ(run("evaluate " + quote(tum) + " --relations " + quote(path("bad.relations")), &out, &err), 1);
  EXPECT_NE(err.find(path("bad.relations") + ":1: expected 8 fields"), std::string::npos) << err;
  EXPECT_EQ(run("evaluate " + quote(tum) + " --relations " + quote(path("none.relations")), &out, &err), 1);
  EXPECT_NE(err.find(path("none.relations")), std::string::npos) << err;
  EXPECT_EQ(run("evaluate " + quote(tum) + " --scanmap " + quote(path("x")), &out, &err), 1);
  EXPECT_NE(err.find("takes 2 argument"), std::string::npos) << err;  // no --relations: P3's form
  write("ok.relations", "1 2 0 0 0 0 0 0\n");
  EXPECT_EQ(run("evaluate " + quote(tum) + " --relations " + quote(path("ok.relations")) + " --json " +
                    quote(path("no/dir/r.json")),
                &out, &err),
            1);
  EXPECT_NE(err.find("no/dir/r.json"), std::string::npos) << err;
  EXPECT_EQ(run("evaluate --help", &out, &err), 0);
  EXPECT_NE(out.find("--relations FILE"), std::string::npos) << out;
  EXPECT_NE(out.find("--scanmap FILE"), std::string::npos) << out;
}

}  // namespace
}  // namespace selfloc
