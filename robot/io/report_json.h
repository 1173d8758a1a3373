#pragma once
// The JSON of the reports (P1-P3, `localize --json`, `evaluate --json`): nlohmann::ordered_json
// documents, so that the keys stay in the order the report lists them.
#include <nlohmann/json.hpp>
#include <string>

namespace selfloc {

using Json = nlohmann::ordered_json;

// A report's number: null when it is not finite (JSON has no NaN or infinity), otherwise the value
// rounded to 10 significant digits, the precision reports have always been written with (more would
// be noise of the last bits, and the figures of a run would not compare with those of earlier runs).
Json reportNumber(double v);

// The document as reports are written: two-space indentation, a newline at the end. Bytes that are
// not UTF-8 in a string (a file name) become U+FFFD rather than an exception.
std::string reportText(const Json& j);

}  // namespace selfloc
