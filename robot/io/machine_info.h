#pragma once
// What a benchmark report says of the machine it ran on (bench scaling and the bench/ programs).
#include <string>

namespace selfloc {

// The CPU's model name from /proc/cpuinfo; "unknown CPU" where there is none.
std::string cpuModel();

// The 1-minute load average; -1 where the system does not give it.
double loadAverage();

}  // namespace selfloc
