#pragma once
// The log a benchmark runs on: $SELFLOC_LOG (absolute, or relative to the repository root, or to the
// current directory), by default intel from ../shared/datasets.
#include <cstdlib>
#include <filesystem>
#include <string>

inline std::string resolveBenchLog() {
  namespace fs = std::filesystem;
  const char* env = std::getenv("SELFLOC_LOG");
  const std::string name = env && *env ? env : "../shared/datasets/intel-corrected.log.gz";
  fs::path p(name);
  if (p.is_absolute()) return p.lexically_normal().string();
  const fs::path from_root = (fs::path(SELFLOC_SOURCE_DIR) / p).lexically_normal();
  if (fs::exists(from_root) || !fs::exists(p)) return from_root.string();
  return fs::absolute(p).lexically_normal().string();
}
