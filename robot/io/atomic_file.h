#pragma once
// Outputs are written to PATH.tmp and renamed over PATH, so an interrupted run never leaves a
// half-written file where a user (or nav2) expects a complete one.
#include <string>

namespace selfloc {

// Writes `content` to `path` atomically; throws IoError naming the path on failure.
void writeFileAtomically(const std::string& path, const std::string& content);

}  // namespace selfloc
