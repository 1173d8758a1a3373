#pragma once
// The real Radish logs for the dataset tests: the folder named by the environment variable
// SELFLOC_DATASETS, else the one CMake was given (SELFLOC_DATASETS_DIR, default ../shared/datasets). A
// test whose log is absent is skipped, saying where it looked; CI always has them.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "sensors/laser/carmen_log.h"

namespace selfloc::testing {

inline std::string datasetsDir() {
  const char* env = std::getenv("SELFLOC_DATASETS");
  return env && *env ? std::string(env) : std::string(SELFLOC_DATASETS_DIR);
}

inline std::string sharedLogPath(const std::string& name) { return datasetsDir() + "/" + name + "-corrected.log.gz"; }

}  // namespace selfloc::testing

// Declares `const laser::CarmenLog var` read from the shared log `name` ("intel", "aces", ...), or
// skips the test. A macro: GTEST_SKIP must return from the test body itself.
#define REQUIRE_SHARED_LOG(var, name)                                                          \
  const std::string var##_path = ::selfloc::testing::sharedLogPath(name);                      \
  if (!std::filesystem::exists(var##_path))                                                    \
    GTEST_SKIP() << var##_path << " is absent: the real-data tests need ../shared/datasets";   \
  const laser::CarmenLog var = laser::readCarmenLog(var##_path)
