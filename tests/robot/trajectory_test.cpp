// Trajectories and their evaluation (protocol P3 of ../shared/BENCHMARK.md): TUM files, the SE(2)
// alignment, ATE, RPE, association by stamp, the reference trajectory of a log, and `selfloc evaluate`.
#include "temp_dir.h"
#include "robot/io/trajectory.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <numbers>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "engine/error.h"
#include "sensors/laser/carmen_log.h"

namespace selfloc::test {

// Defined in report_json_test.cpp (same executable).
std::string jsonError(const std::string& text, std::vector<std::string>* top_keys = nullptr,
                      std::vector<std::string>* strings = nullptr);
// The number under `key` of the top-level object (nlohmann's parser); NaN when absent.
double jsonNumber(const std::string& text, const std::string& key);

namespace {

namespace fs = std::filesystem;

const std::string kOfficeLog = std::string(SELFLOC_DATA_DIR) + "/office.log";
const std::string kBinary = std::string(SELFLOC_BIN_DIR) + "/selfloc";

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string quote(const std::string& s) {
  std::string q = "'";
  for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

double angleDiff(double a, double b) { return std::abs(wrapAngle(a - b)); }

using TempDir = selfloc::testing::TempDirTest;

// A wandering trajectory: n poses, steps of about `step` metres, stamps 0.5 s apart from `t0`.
Trajectory wander(std::size_t n, unsigned seed, double step = 0.2, double t0 = 100.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> turn(-0.3, 0.3), len(0.5 * step, 1.5 * step);
  Trajectory t;
  Pose2 g(1.0, -2.0, 0.4);
  for (std::size_t k = 0; k < n; ++k) {
    t.push_back({t0 + 0.5 * static_cast<double>(k), g});
    g = g * Pose2(len(rng), 0.0, turn(rng));
  }
  return t;
}

Trajectory movedRigidly(const Trajectory& t, const Pose2& T) {
  Trajectory out = t;
  for (auto& p : out) p.pose = T * p.pose;
  return out;
}

std::vector<Pose2> poses(const Trajectory& t) {
  std::vector<Pose2> v;
  for (const auto& p : t) v.push_back(p.pose);
  return v;
}

// ---------------------------------------------------------------------------------------------------
// TUM files

class TrajectoryTum : public TempDir {
 protected:
  // readTum of `content` throws ParseError on `line` with `needle` in the message.
  void expectParseError(const std::string& content, std::size_t line, const std::string& needle) {
    const std::string p = write("bad.tum", content);
    SCOPED_TRACE(content);
    try {
      readTum(p);
      ADD_FAILURE() << "no ParseError";
    } catch (const ParseError& e) {
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_EQ(e.file(), p);
      EXPECT_NE(std::string(e.what()).find(p + ":" + std::to_string(line) + ": "), std::string::npos) << e.what();
      EXPECT_NE(e.message().find(needle), std::string::npos) << "expected '" << needle << "' in: " << e.what();
    }
  }
};

const std::string kGood1 = "1.0 0 0 0 0 0 0 1\n";
const std::string kGood2 = "2.0 1 0 0 0 0 0 1\n";

TEST_F(TrajectoryTum, FormatHasTheTumFieldsWithYawQuaternion) {
  const Trajectory t = {{1.5, Pose2(2.0, -3.0, std::numbers::pi / 2)}, {2.25, Pose2(0.1234567, 0, 0)}};
  EXPECT_EQ(formatTum(t),
            "# t x y z qx qy qz qw\n"
            "1.500000000 2.000000 -3.000000 0.000000 0.000000 0.000000 0.707107 0.707107\n"
            "2.250000000 0.123457 0.000000 0.000000 0.000000 0.000000 0.000000 1.000000\n");
}

TEST_F(TrajectoryTum, RoundTrip) {
  Trajectory t = wander(200, 7);
  t.push_back({t.back().stamp + 1.0, Pose2(-1.0, 2.0, std::numbers::pi)});   // the wrap edges
  t.push_back({t.back().stamp + 1.0, Pose2(-1.0, 2.0, -3.1415)});
  t.push_back({t.back().stamp + 1e-6, Pose2(1e-7, -1e-7, 1e-7)});
  const std::string p = path("t.tum");
  writeTum(t, p);
  EXPECT_FALSE(fs::exists(p + ".tmp"));
  const Trajectory r = readTum(p);
  ASSERT_EQ(r.size(), t.size());
  for (std::size_t k = 0; k < t.size(); ++k) {
    SCOPED_TRACE(k);
    EXPECT_NEAR(r[k].stamp, t[k].stamp, 1e-9);
    EXPECT_NEAR(r[k].pose.x, t[k].pose.x, 5.1e-7);
    EXPECT_NEAR(r[k].pose.y, t[k].pose.y, 5.1e-7);
    EXPECT_LT(angleDiff(r[k].pose.theta, t[k].pose.theta), 3e-6);
  }
}

TEST_F(TrajectoryTum, CommentsBlankLinesTabsAndCrlfAreAccepted) {
  const std::string p = write("t.tum",
                              "# timestamp tx ty tz qx qy qz qw\n\n   \n"
                              "1.0\t2.0 3.0 0.5 0 0 0.0 1.0\r\n"
                              "  # indented comment\n"
                              "+2.5 -1 1e-1 0 0.0005 -0.0005 -1 0   \n");
  const Trajectory t = readTum(p);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_DOUBLE_EQ(t[0].stamp, 1.0);
  EXPECT_DOUBLE_EQ(t[0].pose.x, 2.0);
  EXPECT_DOUBLE_EQ(t[0].pose.y, 3.0);
  EXPECT_DOUBLE_EQ(t[0].pose.theta, 0.0);
  EXPECT_DOUBLE_EQ(t[1].stamp, 2.5);
  EXPECT_DOUBLE_EQ(t[1].pose.y, 0.1);
  // (qz, qw) = (-1, 0): yaw -pi, i.e. pi.
  EXPECT_NEAR(angleDiff(t[1].pose.theta, std::numbers::pi), 0.0, 1e-12);
}

TEST_F(TrajectoryTum, QuaternionSignDoesNotMatter) {
  const double h = 0.5 * 1.2;
  char line[200];
  std::snprintf(line, sizeof line, "1 0 0 0 0 0 %.9f %.9f\n2 0 0 0 0 0 %.9f %.9f\n", std::sin(h), std::cos(h),
                -std::sin(h), -std::cos(h));
  const Trajectory t = readTum(write("t.tum", line));
  ASSERT_EQ(t.size(), 2u);
  EXPECT_NEAR(t[0].pose.theta, 1.2, 1e-8);
  EXPECT_NEAR(angleDiff(t[1].pose.theta, 1.2), 0.0, 1e-8);
}

TEST_F(TrajectoryTum, WrongFieldCount) {
  expectParseError("# c\n" + kGood1 + "2.0 1 0 0 0 0 1\n", 3, "expected 8 fields");
  expectParseError(kGood1 + "2.0 1 0 0 0 0 0 1 7\n", 2, "got 9");
  expectParseError("1.0\n", 1, "got 1");
}

TEST_F(TrajectoryTum, NonNumbers) {
  expectParseError(kGood1 + "2.0 1 abc 0 0 0 0 1\n", 2, "field y 'abc' is not a number");
  expectParseError("1.0x 0 0 0 0 0 0 1\n", 1, "field t '1.0x' is not a number");
  expectParseError(kGood1 + kGood2 + "3.0 1 0 0 0 0 0 1,\n", 3, "field qw");
  expectParseError(std::string("1.0 0 0 0 0 0 0 \x01\xff\n"), 1, "not a number");
}

TEST_F(TrajectoryTum, NanAndInfinity) {
  expectParseError(kGood1 + "2.0 nan 0 0 0 0 0 1\n", 2, "field x 'nan' is not finite");
  expectParseError(kGood1 + "2.0 0 0 0 0 0 0 inf\n", 2, "field qw 'inf' is not finite");
  expectParseError(kGood1 + kGood2 + "NaN 0 0 0 0 0 0 1\n", 3, "field t");
}

TEST_F(TrajectoryTum, NonUnitQuaternion) {
  expectParseError(kGood1 + "2.0 0 0 0 0 0 0 0.5\n", 2, "norm 0.5");
  expectParseError(kGood1 + "2.0 0 0 0 0 0 0 0\n", 2, "not 1");
  expectParseError("1.0 0 0 0 0 0 0.6 0.8017\n", 1, "norm");  // off by 1.4e-3
  EXPECT_EQ(readTum(write("ok.tum", "1.0 0 0 0 0 0 0.6 0.8005\n")).size(), 1u);  // off by 4e-4
}

TEST_F(TrajectoryTum, QuaternionThatIsNotAPureYaw) {
  expectParseError(kGood1 + "2.0 0 0 0 0.707107 0 0 0.707107\n", 2, "not a pure yaw");
  expectParseError(kGood1 + kGood2 + "3.0 0 0 0 0 -0.0011 0 1\n", 3, "qy = -0.0011");
}

TEST_F(TrajectoryTum, NonIncreasingStamps) {
  expectParseError(kGood1 + "# c\n" + kGood1, 3, "stamp 1.0 is not after the previous pose's (1.000000000 on line 1)");
  expectParseError(kGood1 + kGood2 + "1.5 0 0 0 0 0 0 1\n", 3, "not after the previous");
}

TEST_F(TrajectoryTum, EmptyFileIsAParseErrorWithLineZero) {
  expectParseError("", 0, "no poses");
  expectParseError("# only a comment\n\n", 0, "no poses");
}

TEST_F(TrajectoryTum, MissingFileAndDirectoryAreIoErrors) {
  const std::string p = path("missing.tum");
  try {
    readTum(p);
    ADD_FAILURE() << "no IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
  EXPECT_THROW(readTum(dir_.string()), IoError);
}

TEST_F(TrajectoryTum, FormatRejectsWhatTheReaderWould) {
  EXPECT_THROW(formatTum({}), InvalidArgument);
  EXPECT_THROW(formatTum({{1.0, Pose2(std::nan(""), 0, 0)}}), InvalidArgument);
  EXPECT_THROW(formatTum({{std::numeric_limits<double>::infinity(), Pose2()}}), InvalidArgument);
  EXPECT_THROW(formatTum({{1.0, Pose2()}, {1.0, Pose2()}}), InvalidArgument);
  EXPECT_THROW(formatTum({{2.0, Pose2()}, {1.0, Pose2()}}), InvalidArgument);
  const std::string p = path("never.tum");
  EXPECT_THROW(writeTum({}, p), InvalidArgument);
  EXPECT_FALSE(fs::exists(p));
  EXPECT_THROW(writeTum({{1.0, Pose2()}}, path("no/such/dir/t.tum")), IoError);
}

// ---------------------------------------------------------------------------------------------------
// alignSE2 and ATE

std::vector<Vec2> randomPoints(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  std::vector<Vec2> v;
  for (std::size_t k = 0; k < n; ++k) {
    const double x = u(rng);
    v.emplace_back(x, u(rng));
  }
  return v;
}

std::vector<Vec2> applied(const Pose2& T, const std::vector<Vec2>& pts) {
  std::vector<Vec2> out;
  for (const auto& p : pts) out.push_back(T.apply(p));
  return out;
}

TEST(TrajectoryAlign, RecoversAKnownTransformExactly) {
  const std::vector<Vec2> est = randomPoints(100, 3);
  for (const Pose2& T : {Pose2(3.2, -1.7, 2.5), Pose2(-40.0, 12.5, -0.3), Pose2(0.0, 0.0, 0.0),
                         Pose2(1.0, 1.0, std::numbers::pi), Pose2(1e3, -1e3, -3.0)}) {
    const Pose2 A = alignSE2(est, applied(T, est));
    SCOPED_TRACE(::testing::Message() << T.x << " " << T.y << " " << T.theta);
    EXPECT_NEAR(A.x, T.x, 1e-9);
    EXPECT_NEAR(A.y, T.y, 1e-9);
    EXPECT_LT(angleDiff(A.theta, T.theta), 1e-9);
  }
}

TEST(TrajectoryAlign, InvariantToPointOrder) {
  std::vector<Vec2> est = randomPoints(60, 11), ref = applied(Pose2(0.7, 2.0, 1.1), est);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.2);
  for (auto& p : ref) p += Vec2(noise(rng), noise(rng));  // not an exact fit: the optimum is unique
  const Pose2 A = alignSE2(est, ref);
  std::vector<std::size_t> perm(est.size());
  std::iota(perm.begin(), perm.end(), 0);
  for (int trial = 0; trial < 5; ++trial) {
    std::shuffle(perm.begin(), perm.end(), rng);
    std::vector<Vec2> e2, r2;
    for (const std::size_t k : perm) {
      e2.push_back(est[k]);
      r2.push_back(ref[k]);
    }
    const Pose2 B = alignSE2(e2, r2);
    EXPECT_NEAR(B.x, A.x, 1e-12);
    EXPECT_NEAR(B.y, A.y, 1e-12);
    EXPECT_LT(angleDiff(B.theta, A.theta), 1e-12);
  }
}

TEST(TrajectoryAlign, IsTheLeastSquaresOptimum) {
  std::vector<Vec2> est = randomPoints(40, 21), ref = applied(Pose2(-1.0, 0.5, -2.0), est);
  std::mt19937 rng(9);
  std::normal_distribution<double> noise(0.0, 0.5);
  for (auto& p : ref) p += Vec2(noise(rng), noise(rng));
  const Pose2 A = alignSE2(est, ref);
  const auto cost = [&](const Pose2& T) {
    double s = 0;
    for (std::size_t k = 0; k < est.size(); ++k) s += (T.apply(est[k]) - ref[k]).squaredNorm();
    return s;
  };
  const double c = cost(A);
  for (const Pose2& d : {Pose2(1e-4, 0, 0), Pose2(-1e-4, 0, 0), Pose2(0, 1e-4, 0), Pose2(0, -1e-4, 0),
                         Pose2(0, 0, 1e-5), Pose2(0, 0, -1e-5)}) {
    EXPECT_GT(cost(d * A), c);
    EXPECT_GT(cost(A * d), c);
  }
}

TEST(TrajectoryAlign, DegenerateAndBadInputs) {
  const Pose2 one = alignSE2({Vec2(1.0, 2.0)}, {Vec2(4.0, -1.0)});
  EXPECT_DOUBLE_EQ(one.x, 3.0);
  EXPECT_DOUBLE_EQ(one.y, -3.0);
  EXPECT_DOUBLE_EQ(one.theta, 0.0);
  EXPECT_THROW(alignSE2({}, {}), InvalidArgument);
  EXPECT_THROW(alignSE2({Vec2(0, 0)}, {Vec2(0, 0), Vec2(1, 1)}), InvalidArgument);
  EXPECT_THROW(ate({}, {}), InvalidArgument);
}

TEST(TrajectoryAte, ZeroForARigidlyMovedCopy) {
  const std::vector<Vec2> ref = randomPoints(80, 4);
  const Pose2 T(5.0, -3.0, 0.8);
  Pose2 A;
  EXPECT_LT(ate(applied(T, ref), ref, &A), 1e-9);
  // A maps the estimate back onto the reference: A = T^-1.
  const Pose2 Ti = T.inverse();
  EXPECT_NEAR(A.x, Ti.x, 1e-9);
  EXPECT_NEAR(A.y, Ti.y, 1e-9);
  EXPECT_LT(angleDiff(A.theta, Ti.theta), 1e-9);
  // A constant offset of every point is a rigid motion too.
  std::vector<Vec2> shifted = ref;
  for (auto& p : shifted) p += Vec2(0.3, -0.4);
  EXPECT_LT(ate(shifted, ref), 1e-9);
}

TEST(TrajectoryAte, HalfThePointsOffsetByAConstant) {
  // Two halves with the same centroid (the second is the first turned 90 degrees about it): offsetting
  // the second half by d, the best alignment is the translation -d/2 (no rotation), every residual is
  // |d|/2, so ATE = |d|/2 -- also after moving the whole estimate rigidly.
  std::vector<Vec2> a = randomPoints(50, 8);
  Vec2 c = Vec2::Zero();
  for (const auto& p : a) c += p;
  c /= static_cast<double>(a.size());
  std::vector<Vec2> ref, est;
  const Vec2 d(0.3, -0.4);
  const Vec2 centre(2.0, 7.0);
  for (const auto& p : a) {
    const Vec2 q = p - c;
    ref.push_back(centre + q);
    est.push_back(centre + q);
    ref.push_back(centre + Vec2(-q.y(), q.x()));
    est.push_back(centre + Vec2(-q.y(), q.x()) + d);
  }
  Pose2 A;
  EXPECT_NEAR(ate(est, ref, &A), 0.25, 1e-12);
  EXPECT_NEAR(A.x, -0.15, 1e-12);
  EXPECT_NEAR(A.y, 0.2, 1e-12);
  EXPECT_NEAR(A.theta, 0.0, 1e-12);
  EXPECT_NEAR(ate(applied(Pose2(-3.0, 1.0, 2.2), est), ref), 0.25, 1e-9);
}

// ---------------------------------------------------------------------------------------------------
// RPE

TEST(TrajectoryRpe, ZeroForARigidlyMovedCopy) {
  const Trajectory ref = wander(300, 2);
  const RelativeErrors r = rpe(poses(movedRigidly(ref, Pose2(-7.0, 3.0, -2.0))), poses(ref));
  EXPECT_GT(r.pairs, 200u);
  EXPECT_LT(r.trans_m, 1e-9);
  EXPECT_LT(r.rot_deg, 1e-9);
}

TEST(TrajectoryRpe, ConstantYawDriftOfOneDegreePerMetre) {
  // Reference: a straight line along x, a pose every 0.25 m (exact in binary). Estimate: the same steps
  // but turning 0.25 deg each, i.e. 1 deg of yaw drift per metre travelled. Each pair is (i, i + 4),
  // E = (1, 0, 0)^-1 * step^4 with step^4 = (0.25 sum_k (cos k d, sin k d), 4 d), d = 0.25 deg.
  const std::size_t n = 41;
  const double d = degToRad(0.25);
  std::vector<Pose2> ref, est;
  Pose2 g;
  for (std::size_t k = 0; k < n; ++k) {
    ref.emplace_back(0.25 * static_cast<double>(k), 0.0, 0.0);
    est.push_back(g);
    g = g * Pose2(0.25, 0.0, d);
  }
  double px = 0, py = 0;
  for (int k = 0; k < 4; ++k) {
    px += 0.25 * std::cos(k * d);
    py += 0.25 * std::sin(k * d);
  }
  const RelativeErrors r = rpe(est, ref);
  EXPECT_EQ(r.pairs, n - 4);
  EXPECT_NEAR(r.rot_deg, 1.0, 1e-9);
  EXPECT_NEAR(r.trans_m, std::hypot(px - 1.0, py), 1e-12);
  EXPECT_GT(r.trans_m, 0.005);  // about 6.5 mm: the drift bends the 1 m motion
  // The drift is the same wherever the estimate is placed.
  std::vector<Pose2> moved;
  for (const auto& p : est) moved.push_back(Pose2(2.0, -1.0, 0.7) * p);
  const RelativeErrors m = rpe(moved, ref);
  EXPECT_NEAR(m.rot_deg, 1.0, 1e-9);
  EXPECT_NEAR(m.trans_m, r.trans_m, 1e-12);
  // At 2 m spacing the pairs are (i, i + 8): 2 deg per pair.
  const RelativeErrors two = rpe(est, ref, 2.0);
  EXPECT_EQ(two.pairs, n - 8);
  EXPECT_NEAR(two.rot_deg, 2.0, 1e-9);
}

TEST(TrajectoryRpe, NoPairsGivesNaNAndBadInputsThrow) {
  const std::vector<Pose2> still = {Pose2(0, 0, 0), Pose2(0.1, 0, 0), Pose2(0.2, 0, 0)};
  const RelativeErrors r = rpe(still, still);
  EXPECT_EQ(r.pairs, 0u);
  EXPECT_TRUE(std::isnan(r.trans_m));
  EXPECT_TRUE(std::isnan(r.rot_deg));
  EXPECT_THROW(rpe(still, still, 0.0), InvalidArgument);
  EXPECT_THROW(rpe(still, still, -1.0), InvalidArgument);
  EXPECT_THROW(rpe(still, still, std::nan("")), InvalidArgument);
  EXPECT_THROW(rpe(still, {Pose2()}), InvalidArgument);
}

// ---------------------------------------------------------------------------------------------------
// evaluateTrajectory

TEST(TrajectoryEvaluate, RigidlyMovedCopyHasZeroErrors) {
  const Trajectory ref = wander(200, 13);
  const AlignedErrors e = evaluateTrajectory(movedRigidly(ref, Pose2(1.0, 2.0, 3.0)), ref);
  EXPECT_EQ(e.poses, 200u);
  EXPECT_LT(e.ate_rmse_m, 1e-9);
  EXPECT_LT(e.rpe_trans_m, 1e-9);
  EXPECT_LT(e.rpe_rot_deg, 1e-9);
  EXPECT_GT(e.rpe_pairs, 100u);
  const Pose2 Ti = Pose2(1.0, 2.0, 3.0).inverse();
  EXPECT_NEAR(e.alignment.x, Ti.x, 1e-9);
  EXPECT_NEAR(e.alignment.y, Ti.y, 1e-9);
  EXPECT_LT(angleDiff(e.alignment.theta, Ti.theta), 1e-9);
}

TEST(TrajectoryEvaluate, AssociatesASubsetByStampWithinOneMillisecond) {
  const Trajectory ref = wander(300, 17);
  Trajectory est;
  std::vector<Pose2> expect_est, expect_ref;
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (std::size_t k = 0; k < ref.size(); k += 3) {
    const double dt = k % 2 == 0 ? 0.0009 : -0.0004;  // within 1 ms, either side
    const Pose2 p = Pose2(noise(rng), noise(rng), noise(rng)) * ref[k].pose;
    est.push_back({ref[k].stamp + dt, p});
    expect_est.push_back(p);
    expect_ref.push_back(ref[k].pose);
  }
  // Poses that must not be associated: between reference stamps (0.25 s away), 2 ms off, past the end.
  Trajectory with_extra = est;
  with_extra.push_back({ref[1].stamp + 0.25, Pose2()});
  with_extra.push_back({ref[2].stamp + 0.002, Pose2()});
  with_extra.push_back({ref.back().stamp + 10.0, Pose2()});
  std::sort(with_extra.begin(), with_extra.end(),
            [](const StampedPose& a, const StampedPose& b) { return a.stamp < b.stamp; });

  const AlignedErrors e = evaluateTrajectory(with_extra, ref);
  EXPECT_EQ(e.poses, 100u);
  std::vector<Vec2> ex, rx;
  for (std::size_t k = 0; k < expect_est.size(); ++k) {
    ex.push_back(expect_est[k].translation());
    rx.push_back(expect_ref[k].translation());
  }
  const RelativeErrors rel = rpe(expect_est, expect_ref);
  EXPECT_DOUBLE_EQ(e.ate_rmse_m, ate(ex, rx));
  EXPECT_DOUBLE_EQ(e.rpe_trans_m, rel.trans_m);
  EXPECT_DOUBLE_EQ(e.rpe_rot_deg, rel.rot_deg);
  EXPECT_EQ(e.rpe_pairs, rel.pairs);
  EXPECT_GT(e.ate_rmse_m, 0.01);
}

TEST(TrajectoryEvaluate, KnownErrorsThroughTheStampAssociation) {
  // The yaw-drift trajectory of the RPE test, stamped by index and passed as every other pose.
  // Only the even indices are estimated: the associated poses are 0.5 m apart, the pairs are (i, i + 2)
  // of that list, each spanning 4 steps of the drift.
  const double d = degToRad(0.25);
  Trajectory ref, est;
  Pose2 g;
  for (std::size_t k = 0; k < 41; ++k) {
    ref.push_back({static_cast<double>(k), Pose2(0.25 * static_cast<double>(k), 0.0, 0.0)});
    if (k % 2 == 0) est.push_back({static_cast<double>(k), g});
    g = g * Pose2(0.25, 0.0, d);
  }
  double px = 0, py = 0;
  for (int k = 0; k < 4; ++k) {
    px += 0.25 * std::cos(k * d);
    py += 0.25 * std::sin(k * d);
  }
  const AlignedErrors e = evaluateTrajectory(est, ref);
  EXPECT_EQ(e.poses, 21u);
  EXPECT_EQ(e.rpe_pairs, 19u);
  EXPECT_NEAR(e.rpe_rot_deg, 1.0, 1e-9);
  EXPECT_NEAR(e.rpe_trans_m, std::hypot(px - 1.0, py), 1e-12);
  EXPECT_GT(e.ate_rmse_m, 0.01);  // the drifting arc does not fit the straight line
}

TEST(TrajectoryEvaluate, AReferencePoseIsUsedOnce) {
  const Trajectory ref = wander(50, 3);
  Trajectory est = ref;
  est.insert(est.begin() + 10, {ref[10].stamp - 0.0008, Pose2(100, 100, 0)});  // same reference pose, farther
  const AlignedErrors e = evaluateTrajectory(est, ref);
  EXPECT_EQ(e.poses, 50u);
  EXPECT_LT(e.ate_rmse_m, 1e-9);  // the nearer (exact) one was kept
}

TEST(TrajectoryEvaluate, FewerThanTwoAssociatedPosesIsAnError) {
  const Trajectory ref = wander(50, 3);
  Trajectory shifted = ref;
  for (auto& p : shifted) p.stamp += 0.0015;
  EXPECT_THROW(evaluateTrajectory(shifted, ref), InvalidArgument);
  try {
    evaluateTrajectory({ref[4]}, ref);
    ADD_FAILURE() << "no InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("only 1 of the 1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(evaluateTrajectory({}, ref), InvalidArgument);
  EXPECT_THROW(evaluateTrajectory(ref, {}), InvalidArgument);
  EXPECT_NO_THROW(evaluateTrajectory({ref[4], ref[5]}, ref));
}

TEST(TrajectoryEvaluate, BadReferenceOrSpacingIsAnError) {
  Trajectory ref = wander(20, 3);
  EXPECT_THROW(evaluateTrajectory(ref, ref, 0.0), InvalidArgument);
  EXPECT_THROW(evaluateTrajectory(ref, ref, -1.0), InvalidArgument);
  ref[5].stamp = ref[4].stamp;
  EXPECT_THROW(evaluateTrajectory(ref, ref), InvalidArgument);
}

TEST(TrajectoryEvaluate, NoRpePairsGivesNaN) {
  Trajectory ref;
  for (int k = 0; k < 5; ++k) ref.push_back({static_cast<double>(k), Pose2(0.1 * k, 0, 0)});
  const AlignedErrors e = evaluateTrajectory(ref, ref);
  EXPECT_EQ(e.poses, 5u);
  EXPECT_EQ(e.rpe_pairs, 0u);
  EXPECT_TRUE(std::isnan(e.rpe_trans_m));
  EXPECT_LT(e.ate_rmse_m, 1e-12);
}

// ---------------------------------------------------------------------------------------------------
// Reference trajectories of logs

laser::CarmenLog logWithStamps(const std::vector<double>& stamps) {
  laser::CarmenLog log;
  log.path = "test.log";
  for (std::size_t k = 0; k < stamps.size(); ++k) {
    laser::LogScan s;
    s.pose = Pose2(static_cast<double>(k), 0.5, 0.1 * static_cast<double>(k));
    s.stamp = stamps[k];
    log.scans.push_back(s);
  }
  return log;
}

TEST(TrajectoryReference, OfficeLogHas534StampedPoses) {
  if (!fs::exists(kOfficeLog)) GTEST_SKIP() << kOfficeLog << " not found";
  const laser::CarmenLog log = laser::readCarmenLog(kOfficeLog);
  const Trajectory t = referenceTrajectory(log);
  ASSERT_EQ(t.size(), 534u);
  const std::vector<double> stamps = scanStamps(log);
  for (std::size_t k = 0; k < t.size(); ++k) {
    EXPECT_EQ(t[k].stamp, log.scans[k].stamp);  // office.log's stamps increase
    EXPECT_EQ(t[k].stamp, stamps[k]);
    EXPECT_EQ(t[k].pose.x, log.scans[k].pose.x);
    EXPECT_EQ(t[k].pose.y, log.scans[k].pose.y);
    EXPECT_EQ(t[k].pose.theta, log.scans[k].pose.theta);
  }
  EXPECT_EQ(scanStamp(log, 0), log.scans[0].stamp);
  EXPECT_EQ(scanStamp(log, 533), log.scans[533].stamp);
  // It evaluates against itself with zero error.
  const AlignedErrors e = evaluateTrajectory(t, t);
  EXPECT_EQ(e.poses, 534u);
  EXPECT_EQ(e.ate_rmse_m, 0.0);
  EXPECT_GT(e.rpe_pairs, 0u);
}

TEST(TrajectoryReference, StampsThatDoNotIncreaseAreReplacedByTheScanIndex) {
  for (const std::vector<double>& bad : {std::vector<double>{0, 0, 0, 0}, std::vector<double>{1, 2, 2, 3},
                                         std::vector<double>{1, 2, 1.5, 3}, std::vector<double>{1, std::nan(""), 3, 4}}) {
    const laser::CarmenLog log = logWithStamps(bad);
    const Trajectory t = referenceTrajectory(log);
    ASSERT_EQ(t.size(), 4u);
    for (std::size_t k = 0; k < 4; ++k) {
      EXPECT_EQ(t[k].stamp, static_cast<double>(k));
      EXPECT_EQ(scanStamp(log, k), static_cast<double>(k));
      EXPECT_EQ(t[k].pose.x, log.scans[k].pose.x);
    }
  }
  const laser::CarmenLog good = logWithStamps({0.5, 0.75, 3.0});
  EXPECT_EQ(scanStamps(good), (std::vector<double>{0.5, 0.75, 3.0}));
  EXPECT_EQ(scanStamp(good, 2), 3.0);
  EXPECT_THROW(scanStamp(good, 3), InvalidArgument);
  EXPECT_TRUE(referenceTrajectory(laser::CarmenLog{}).empty());
}

// ---------------------------------------------------------------------------------------------------
// `selfloc evaluate` (the binary; skipped when it was not built)

struct CliRun {
  int exit_code = -1;
  bool signaled = false;
  std::string out, err, command;
};

class TrajectoryCli : public TempDir {
 protected:
  void SetUp() override {
    if (!fs::exists(kBinary)) GTEST_SKIP() << kBinary << " not built";
    if (!fs::exists(kOfficeLog)) GTEST_SKIP() << kOfficeLog << " not found";
    TempDir::SetUp();
  }

  CliRun run(const std::string& args) const {
    CliRun r;
    const std::string out = path(".stdout"), err = path(".stderr");
    r.command = quote(kBinary) + " " + args;
    const int status = std::system((r.command + " >" + quote(out) + " 2>" + quote(err) + " </dev/null").c_str());
    if (status != -1 && WIFEXITED(status)) {
      r.exit_code = WEXITSTATUS(status);
      r.signaled = r.exit_code > 128;
    } else {
      r.signaled = true;
    }
    r.out = readFile(out);
    r.err = readFile(err);
    return r;
  }

  void expectError(const std::string& args, const std::string& needle) const {
    const CliRun r = run(args);
    SCOPED_TRACE(r.command);
    EXPECT_FALSE(r.signaled) << r.err;
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_EQ(r.err.rfind("selfloc: error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << "expected '" << needle << "' in: " << r.err;
    EXPECT_EQ(r.err.find("unexpected"), std::string::npos) << r.err;
  }

  std::string referenceTum(const std::string& name = "ref.tum") const {
    const std::string p = path(name);
    writeTum(referenceTrajectory(laser::readCarmenLog(kOfficeLog)), p);
    return p;
  }
};

// The number after "KEY": in a flat JSON object (NaN when absent or null).
TEST_F(TrajectoryCli, EvaluateReferenceOfOfficeGivesZeroAte) {
  const std::string tum = referenceTum(), json = path("e.json");
  const CliRun r = run("evaluate " + quote(tum) + " " + quote(kOfficeLog) + " --json " + quote(json));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_NE(r.out.find("poses       534 of 534 associated"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("ATE RMSE    0.0000 m"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("RPE (1 m)   0.0000 m  0.000 deg"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(json + ".tmp"));
  const std::string text = readFile(json);
  std::vector<std::string> keys;
  ASSERT_EQ(jsonError(text, &keys), "") << text;
  for (const std::string k : {"poses", "ate_rmse_m", "rpe_trans_m", "rpe_rot_deg", "rpe_pairs"})
    EXPECT_NE(std::find(keys.begin(), keys.end(), k), keys.end()) << k << " missing in " << text;
  EXPECT_EQ(jsonNumber(text, "poses"), 534.0);
  EXPECT_LT(jsonNumber(text, "ate_rmse_m"), 1e-6) << text;
  EXPECT_LT(jsonNumber(text, "rpe_trans_m"), 1e-5) << text;
  EXPECT_LT(jsonNumber(text, "rpe_rot_deg"), 1e-3) << text;
  EXPECT_GT(jsonNumber(text, "rpe_pairs"), 400.0) << text;
}

TEST_F(TrajectoryCli, EvaluateSubsetMovedRigidlyAndSpacing) {
  const Trajectory ref = referenceTrajectory(laser::readCarmenLog(kOfficeLog));
  Trajectory est;
  for (std::size_t k = 0; k < ref.size(); k += 5) est.push_back({ref[k].stamp, Pose2(10.0, -4.0, 1.0) * ref[k].pose});
  writeTum(est, path("est.tum"));
  const std::string json = path("e.json");
  const CliRun r = run("evaluate " + quote(path("est.tum")) + " " + quote(kOfficeLog) + " --spacing 2 --json " + quote(json));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("poses       107 of 107 associated"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("RPE (2 m)"), std::string::npos) << r.out;
  const std::string text = readFile(json);
  EXPECT_EQ(jsonNumber(text, "poses"), 107.0);
  EXPECT_LT(jsonNumber(text, "ate_rmse_m"), 1e-5) << text;
  EXPECT_LT(jsonNumber(text, "rpe_rot_deg"), 1e-3) << text;
}

TEST_F(TrajectoryCli, EvaluateHelpAndListing) {
  const CliRun h = run("evaluate --help");
  EXPECT_EQ(h.exit_code, 0);
  EXPECT_EQ(h.out.rfind("usage: selfloc evaluate TRAJ.tum LOG ", 0), 0u) << h.out;
  EXPECT_NE(h.out.find("--spacing METRES"), std::string::npos) << h.out;
  EXPECT_NE(h.out.find("--json FILE"), std::string::npos) << h.out;
  const CliRun top = run("--help");
  EXPECT_NE(top.out.find("  evaluate "), std::string::npos) << top.out;
}

TEST_F(TrajectoryCli, EvaluateBadInputsAreErrors) {
  const std::string tum = referenceTum();
  const std::string log = quote(kOfficeLog);
  expectError("evaluate " + quote(path("missing.tum")) + " " + log, path("missing.tum"));
  expectError("evaluate " + quote(tum) + " " + quote(path("missing.log")), path("missing.log"));
  const std::string bad = write("bad.tum", "# c\n1.0 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 1\n");
  expectError("evaluate " + quote(bad) + " " + log, bad + ":3: expected 8 fields");
  const std::string yaw = write("roll.tum", "1.0 0 0 0 0.707107 0 0 0.707107\n");
  expectError("evaluate " + quote(yaw) + " " + log, "not a pure yaw");
  const std::string empty = write("empty.tum", "");
  expectError("evaluate " + quote(empty) + " " + log, empty + ":0:");
  const std::string far = write("far.tum", "1000000 0 0 0 0 0 0 1\n1000001 0 0 0 0 0 0 1\n");
  expectError("evaluate " + quote(far) + " " + log, "need at least 2");
  expectError("evaluate " + quote(tum) + " " + log + " --spacing 0", "--spacing");
  expectError("evaluate " + quote(tum) + " " + log + " --spacing -1", "--spacing");
  expectError("evaluate " + quote(tum) + " " + log + " --spacing abc", "--spacing");
  expectError("evaluate " + quote(tum), "takes 2 argument");
  expectError("evaluate " + quote(tum) + " " + log + " --frobnicate", "frobnicate");
  expectError("evaluate " + quote(tum) + " " + log + " --json " + quote(path("no/dir/e.json")), "no/dir/e.json");
  EXPECT_FALSE(fs::exists(path("no/dir/e.json")));
  // A log given where the trajectory belongs.
  expectError("evaluate " + log + " " + log, kOfficeLog + ":");
}

}  // namespace
}  // namespace selfloc::test
