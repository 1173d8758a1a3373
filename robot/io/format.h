#pragma once
// printf into a std::string of whatever length the result needs (a fixed buffer cut tables short for
// long dataset or method names).
#include <string>

namespace selfloc {

__attribute__((format(printf, 1, 2))) std::string formatString(const char* format, ...);

}  // namespace selfloc
