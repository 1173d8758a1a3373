#pragma once
// The real Radish logs in ../shared/datasets (SELFLOC_DATASETS_DIR), for the dataset tests. A test
// whose log is absent is skipped, saying why; CI always has them.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "sensors/laser/carmen_log.h"

namespace selfloc::testing {

inline std::string sharedLogPath(const std::string& name) {
  return std::string(SELFLOC_DATASETS_DIR) + "/" + name + "-corrected.log.gz";
}

}  // namespace selfloc::testing

// Declares `const laser::CarmenLog var` read from the shared log `name` ("intel", "aces", ...), or
// skips the test. A macro: GTEST_SKIP must return from the test body itself.
#define REQUIRE_SHARED_LOG(var, name)                                                          \
  const std::string var##_path = ::selfloc::testing::sharedLogPath(name);                      \
  if (!std::filesystem::exists(var##_path))                                                    \
    GTEST_SKIP() << var##_path << " is absent: the real-data tests need ../shared/datasets";   \
  const laser::CarmenLog var = laser::readCarmenLog(var##_path)
