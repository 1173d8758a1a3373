// The command names the issues use are the groups' own subcommands: `simulate floorcam|omni|explore`
// and `bench plan` print the same help as `floorcam simulate`, `omni simulate`, `plan explore` and
// `plan bench`.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>

namespace {

std::string run(const std::string& args) {
  std::string out;
  FILE* p = popen((std::string(SELFLOC_BIN_DIR) + "/selfloc " + args + " 2>&1").c_str(), "r");
  char buf[4096];
  while (p && fgets(buf, sizeof buf, p)) out += buf;
  if (p) pclose(p);
  return out;
}

TEST(CliAliases, SimulateAndBenchNamesReachTheGroups) {
  if (!std::filesystem::exists(std::string(SELFLOC_BIN_DIR) + "/selfloc")) GTEST_SKIP() << "selfloc not built";
  for (const auto& [alias, own] : {std::pair{"simulate floorcam", "floorcam simulate"},
                                   std::pair{"simulate omni", "omni simulate"},
                                   std::pair{"simulate explore", "plan explore"},
                                   std::pair{"bench plan", "plan bench"}}) {
    const std::string a = run(std::string(alias) + " --help"), b = run(std::string(own) + " --help");
    EXPECT_FALSE(a.empty()) << alias;
    EXPECT_EQ(a, b) << alias << " vs " << own;
  }
  // The laser simulator keeps its name.
  EXPECT_NE(run("simulate --help").find("PLAN OUT_LOG"), std::string::npos);
}

}  // namespace
