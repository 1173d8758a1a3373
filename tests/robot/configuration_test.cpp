// The one configuration (robot/config): the shipped file is the code's defaults, unknown keys and bad
// values are errors naming the key and line, and a changed knob reaches the engine.
#include "robot/config/configuration.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "engine/error.h"
#include "temp_dir.h"

namespace selfloc::config {
namespace {

const std::string kShipped = std::string(SELFLOC_SOURCE_DIR) + "/robot/config/defaults.yaml";

std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string errorOf(const std::string& yaml) {
  try {
    parseConfiguration(yaml, "test.yaml");
  } catch (const ParseError& e) {
    return e.what();
  }
  return "";
}

TEST(Configuration, ShippedFileIsTheCodesDefaults) {
  // If this fails after a default changed in code: build/bin/selfloc config > robot/config/defaults.yaml
  ASSERT_TRUE(std::filesystem::exists(kShipped)) << kShipped;
  EXPECT_EQ(readText(kShipped), configurationYaml(defaultConfiguration()));
  const Configuration loaded = loadConfiguration(kShipped);
  EXPECT_EQ(configurationYaml(loaded), configurationYaml(defaultConfiguration()));
}

TEST(Configuration, RoundTripIsExactForEveryDouble) {
  Configuration c = defaultConfiguration();
  c.matcher.corners.min_amplitude = 0.1 + 0.2;  // not a short decimal
  c.integrate.loops.localizer.sigma = 1.0 / 3.0;
  c.localizer.decide = LocalizerDecision::SegmentVote;
  c.threads = 3;
  const Configuration back = parseConfiguration(configurationYaml(c), "round-trip");
  EXPECT_EQ(back.matcher.corners.min_amplitude, 0.1 + 0.2);
  EXPECT_EQ(back.integrate.loops.localizer.sigma, 1.0 / 3.0);
  EXPECT_EQ(back.localizer.decide, LocalizerDecision::SegmentVote);
  EXPECT_EQ(back.threads, 3);
  EXPECT_EQ(configurationYaml(back), configurationYaml(c));
}

TEST(Configuration, OneKnobChangesOnlyThatKnob) {
  const Configuration c = parseConfiguration("integrate:\n  loops:\n    radius: 6.5\n", "one.yaml");
  EXPECT_EQ(c.integrate.loops.radius, 6.5);
  Configuration expected = defaultConfiguration();
  expected.integrate.loops.radius = 6.5;
  EXPECT_EQ(configurationYaml(c), configurationYaml(expected));
}

TEST(Configuration, UnknownKeysNameTheKeyAndLine) {
  EXPECT_EQ(errorOf("threads: 1\nmatcher:\n  corners:\n    vertex_tolerence: 3\n"),
            "test.yaml:4: unknown key 'matcher.corners.vertex_tolerence'");
  EXPECT_EQ(errorOf("tresholds: 1\n"), "test.yaml:1: unknown key 'tresholds'");
}

TEST(Configuration, BadValuesAreErrors) {
  EXPECT_NE(errorOf("threads: two\n").find("'threads' must be a whole number"), std::string::npos);
  EXPECT_NE(errorOf("threads: -1\n").find("threads"), std::string::npos);
  EXPECT_NE(errorOf("matcher:\n  free_space_weight: .nan\n").find("test.yaml:2: 'matcher.free_space_weight' must be a finite number"),
            std::string::npos);
  EXPECT_NE(errorOf("matcher:\n  max_corners: -3\n").find("out of range"), std::string::npos);
  EXPECT_NE(errorOf("matcher: 3\n").find("'matcher.' must be a map"), std::string::npos);
  EXPECT_NE(errorOf("matcher:\n  method: sideways\n").find("test.yaml:2: 'matcher.method'"), std::string::npos);
  EXPECT_NE(errorOf("localizer:\n  decide: maybe\n").find("likelihood or eq12"), std::string::npos);
  EXPECT_NE(errorOf("integrate: {local_map_scans: [1, 2]}\n").find("single value"), std::string::npos);
  EXPECT_NE(errorOf("a: [unclosed\n").find("not valid YAML"), std::string::npos);
  // Values each struct's validate() refuses come back naming the file.
  EXPECT_NE(errorOf("vote_grid:\n  resolution: 0\n").find("test.yaml:0:"), std::string::npos);
  EXPECT_THROW(loadConfiguration("/nonexistent/selfloc.yaml"), IoError);
}

TEST(Configuration, EmptyFileIsTheDefaults) {
  EXPECT_EQ(configurationYaml(parseConfiguration("", "empty.yaml")), configurationYaml(defaultConfiguration()));
  EXPECT_EQ(configurationYaml(parseConfiguration("# nothing\n", "c.yaml")), configurationYaml(defaultConfiguration()));
}

// The knob reaches the engine: the same scan cut into segments with the default minimum segment length
// and with a minimum longer than any wall of the office gives segments, then none.
class ConfigurationCli : public selfloc::testing::TempDirTest {};

TEST_F(ConfigurationCli, AKnobInTheFileReachesTheEngine) {
  const std::string bin = std::string(SELFLOC_BIN_DIR) + "/selfloc";
  if (!std::filesystem::exists(bin)) GTEST_SKIP() << bin << " not built";
  const std::string log = std::string(SELFLOC_DATA_DIR) + "/office.log";
  const std::string cfg = path("long.yaml");
  std::ofstream(cfg) << "extraction:\n  min_length: 50.0\n";
  auto run = [&](const std::string& extra) {
    std::string out;
    FILE* p = popen((bin + " segments " + log + " 3" + extra + " 2>&1").c_str(), "r");
    char buf[4096];
    while (p && fgets(buf, sizeof buf, p)) out += buf;
    if (p) pclose(p);
    return out;
  };
  const std::string plain = run(""), long_min = run(" --config " + cfg);
  EXPECT_NE(plain.find("segments"), std::string::npos) << plain;
  EXPECT_EQ(plain.find(", 0 segments"), std::string::npos) << plain;
  EXPECT_NE(long_min.find(", 0 segments"), std::string::npos) << long_min;
  const std::string bad = path("bad.yaml");
  std::ofstream(bad) << "extraction:\n  min_lenght: 1.0\n";
  EXPECT_NE(run(" --config " + bad).find("selfloc: error: " + bad + ":2: unknown key 'extraction.min_lenght'"),
            std::string::npos);
}

}  // namespace
}  // namespace selfloc::config
