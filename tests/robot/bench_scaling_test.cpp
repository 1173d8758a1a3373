// `selfloc bench scaling` (protocol P4) on tiny sizes: the report's structure, bit-identical results at
// every thread count, the JSON keys and the PNG, and bad options as clear errors that write nothing.
// No timed assertion: only that times were measured.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "engine/error.h"
#include "robot/cli/bench_scaling.h"
#include "temp_dir.h"

namespace {

namespace fs = std::filesystem;
using selfloc::bench::ScalingOptions;

ScalingOptions tiny() {
  ScalingOptions o;
  o.log = "generated";
  o.threads_max = 3;
  o.reps = 1;
  o.pairs = 6;
  o.queries = 3;
  o.image_width_px = 64;
  o.image_height_px = 120;  // three bands of rows
  o.frames = 1;
  o.robots = 24;
  o.measurements = 3;
  o.robot_grain = 4;
  o.stream_mb = 1;
  o.fma_gflop = 0.002;
  return o;
}

TEST(BenchScaling, EveryKernelAtEveryThreadCountIsIdenticalAndMeasured) {
  const auto r = selfloc::bench::runScaling(tiny());
  EXPECT_EQ(r.log, "generated");
  ASSERT_EQ(r.limits.threads, (std::vector<int>{1, 2, 3}));
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_GT(r.limits.triad_gbps[i], 0.0);
    EXPECT_GT(r.limits.fma_gflops[i], 0.0);
  }
  std::set<std::string> names;
  for (const auto& k : r.kernels) {
    names.insert(k.name);
    EXPECT_TRUE(k.identical) << k.name;
    EXPECT_GT(k.items_per_pass, 0u) << k.name;
    ASSERT_EQ(k.threads, (std::vector<int>{1, 2, 3})) << k.name;
    ASSERT_EQ(k.throughput.size(), 3u);
    for (double t : k.throughput) EXPECT_GT(t, 0.0) << k.name;
    EXPECT_EQ(k.speedup[0], 1.0) << k.name;
    EXPECT_DOUBLE_EQ(k.speedup[2], k.throughput[2] / k.throughput[0]) << k.name;
    EXPECT_DOUBLE_EQ(k.efficiency[1], k.speedup[1] / 2) << k.name;
    EXPECT_GE(k.speedup_max, 1.0) << k.name;
    EXPECT_GT(k.bytes_per_item + k.flops_per_item, 0.0) << k.name;
    EXPECT_TRUE(k.bound == "memory" || k.bound == "arithmetic") << k.name;
  }
  EXPECT_EQ(names, (std::set<std::string>{"evaluation", "gaussian", "moments", "cooperative"}));
  const auto j = nlohmann::json::parse(selfloc::bench::scalingJson(r));
  ASSERT_TRUE(j.contains("kernels"));
  ASSERT_EQ(j["kernels"].size(), 4u);
  for (const auto& k : j["kernels"]) {
    for (const char* key : {"name", "threads", "throughput", "speedup_max", "identical", "unit", "limit", "speedup",
                            "efficiency"})
      EXPECT_TRUE(k.contains(key)) << key;
    EXPECT_TRUE(k["identical"].get<bool>());
    EXPECT_EQ(k["threads"].size(), k["throughput"].size());
    for (const char* key : {"kind", "value", "unit", "fraction"}) EXPECT_TRUE(k["limit"].contains(key)) << key;
  }
  for (const char* key : {"triad_gbps", "fma_gflops", "threads"}) EXPECT_TRUE(j["limits"].contains(key)) << key;
}

TEST(BenchScaling, BadOptionsNameTheOption) {
  auto expectBad = [](ScalingOptions o, const std::string& option) {
    try {
      selfloc::bench::runScaling(o);
      ADD_FAILURE() << option << " was accepted";
    } catch (const selfloc::InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(option), std::string::npos) << e.what();
    }
  };
  ScalingOptions o = tiny();
  o.reps = 0;
  expectBad(o, "--reps");
  o = tiny();
  o.threads_max = -1;
  expectBad(o, "--threads-max");
  o = tiny();
  o.robots = 1;
  expectBad(o, "--robots");
  o = tiny();
  o.window_px = 4;
  expectBad(o, "--window");
  o = tiny();
  o.log = "/nonexistent/bench.log";
  o.fallback_to_generated = false;
  EXPECT_THROW(selfloc::bench::runScaling(o), selfloc::IoError);
}

const std::string kBinary = std::string(SELFLOC_BIN_DIR) + "/selfloc";

class BenchCli : public selfloc::testing::TempDirTest {
 protected:
  void SetUp() override {
    if (!fs::exists(kBinary)) GTEST_SKIP() << kBinary << " not built";
    TempDirTest::SetUp();
  }
  int run(const std::string& args, std::string* err = nullptr) const {
    const std::string e = path(".stderr");
    const int status = std::system((kBinary + " " + args + " >/dev/null 2>" + e + " </dev/null").c_str());
    if (err) {
      std::ifstream in(e);
      *err = {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    }
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  const std::string kTiny =
      "bench scaling --log generated --threads-max 2 --reps 1 --pairs 4 --queries 2 --width 48 --height 64 "
      "--frames 1 --robots 12 --measurements 2 --stream-mb 1 --fma-gflop 0.002";
};

TEST_F(BenchCli, ScalingWritesTheJsonAndThePlot) {
  const std::string json = path("p4.json"), png = path("p4.png");
  ASSERT_EQ(run(kTiny + " --json " + json + " --png " + png), 0);
  std::ifstream in(json);
  const auto j = nlohmann::json::parse(in);
  ASSERT_EQ(j["kernels"].size(), 4u);
  for (const auto& k : j["kernels"]) {
    EXPECT_TRUE(k["identical"].get<bool>()) << k["name"];
    EXPECT_EQ(k["threads"], nlohmann::json({1, 2}));
  }
  const cv::Mat img = cv::imread(png);
  EXPECT_FALSE(img.empty());
}

TEST_F(BenchCli, BadOptionsAreClearErrorsAndWriteNothing) {
  const std::string json = path("p4.json");
  std::string err;
  // Options are checked before any work (and before the log is read).
  EXPECT_EQ(run("bench scaling --reps 0 --json " + json, &err), 1);
  EXPECT_NE(err.find("--reps"), std::string::npos) << err;
  EXPECT_EQ(run("bench scaling --robots 1 --json " + json, &err), 1);
  EXPECT_NE(err.find("--robots"), std::string::npos) << err;
  EXPECT_EQ(run("bench scaling --log /nonexistent/x.log --json " + json, &err), 1);
  EXPECT_NE(err.find("/nonexistent/x.log"), std::string::npos) << err;
  EXPECT_NE(run(kTiny + " --no-such-option", &err), 0);
  EXPECT_NE(err.find("no-such-option"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(json));
  EXPECT_EQ(run("bench nothing", &err), 2);
  EXPECT_NE(err.find("nothing"), std::string::npos) << err;
}

TEST_F(BenchCli, MomentsAndPlanStillAnswer) {
  EXPECT_EQ(run("bench moments --help"), 0);
  EXPECT_EQ(run("bench moments --width 32 --height 32 --reps 1 --threads 2"), 0);
  EXPECT_EQ(run("bench plan --help"), 0);
  EXPECT_EQ(run("bench --help"), 0);
}

}  // namespace
