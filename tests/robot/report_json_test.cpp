// The reports' JSON (robot/io/report_json.h): numbers at 10 significant digits, null for what is not
// finite, keys in the order written, strings escaped so that they decode to what was written. Every
// document is checked with nlohmann's strict parser (RFC 8259) and, where python3 exists, with
// python's json module as an independent second opinion.
//
// The checker and the python helper are also used by pairs_protocol_test.cpp, cli_test.cpp and
// trajectory_test.cpp (same executable); they declare the functions below themselves.
#include "robot/io/report_json.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

namespace selfloc::test {

// Returns "" when `text` is exactly one JSON value (surrounded by optional whitespace), otherwise
// nlohmann's message (with the byte offset). When the value is an object and `top_keys` is given, its
// keys are appended in document order. `strings`, when given, receives every decoded string (keys and
// values) in document order.
std::string jsonError(const std::string& text, std::vector<std::string>* top_keys = nullptr,
                      std::vector<std::string>* strings = nullptr);
// 0: python3's json.load accepts `text`; 1: it rejects it; -1: python3 is not available.
int pythonJsonCheck(const std::string& text);
// The number under `key` of the top-level object of `text`; NaN when absent, null or not a number.
double jsonNumber(const std::string& text, const std::string& key);

namespace {
void collectStrings(const Json& j, std::vector<std::string>& out) {
  if (j.is_string()) {
    out.push_back(j.get<std::string>());
  } else if (j.is_object()) {
    for (const auto& [k, v] : j.items()) {
      out.push_back(k);
      collectStrings(v, out);
    }
  } else if (j.is_array()) {
    for (const Json& v : j) collectStrings(v, out);
  }
}
}  // namespace

std::string jsonError(const std::string& text, std::vector<std::string>* top_keys, std::vector<std::string>* strings) {
  Json j;
  try {
    j = Json::parse(text);
  } catch (const Json::parse_error& e) {
    return e.what();
  }
  if (top_keys && j.is_object())
    for (const auto& [k, v] : j.items()) top_keys->push_back(k);
  if (strings) collectStrings(j, *strings);
  return "";
}

double jsonNumber(const std::string& text, const std::string& key) {
  const Json j = Json::parse(text, nullptr, false);
  if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return std::nan("");
  return j[key].get<double>();
}

int pythonJsonCheck(const std::string& text) {
  static const bool have_python = std::system("python3 -c 'import json' >/dev/null 2>&1") == 0;
  if (!have_python) return -1;
  static int counter = 0;
  const auto path = std::filesystem::temp_directory_path() /
                    ("selfloc_json_check_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".json");
  {
    std::ofstream out(path, std::ios::binary);
    out << text;
  }
  const std::string cmd =
      "python3 -c 'import json,sys; json.load(sys.stdin)' < '" + path.string() + "' >/dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  std::filesystem::remove(path);
  return rc == 0 ? 0 : 1;
}

namespace {

// Both checkers must accept `doc`.
void expectValidJson(const std::string& doc) {
  EXPECT_EQ(jsonError(doc), "") << doc;
  const int py = pythonJsonCheck(doc);
  if (py >= 0) {
    EXPECT_EQ(py, 0) << "python3 rejects:\n" << doc;
  }
}

// The checker itself must reject what is not JSON, or the tests below prove nothing.
TEST(JsonChecker, RejectsInvalidDocuments) {
  for (const char* bad : {"", "{", "}", "[1,]", "{\"a\":1,}", "{\"a\" 1}", "[1 2]", "nan", "NaN", "inf",
                          "-inf", "[01]", "\"a", "\"\t\"", "\"\\x\"", "{a:1}", "[1]]", "1.", ".5", "[true false]",
                          "{\"a\":1}{}", "\"\\u12\""}) {
    EXPECT_NE(jsonError(bad), "") << "accepted: " << bad;
  }
  for (const char* good : {"{}", "[]", "0", "-0.5e+3", "\"\\u00e9\\n\"", "{\"a\":[1,{\"b\":null}],\"c\":true}",
                           "  [ 1 , 2 ]  "}) {
    EXPECT_EQ(jsonError(good), "") << good;
  }
}

TEST(ReportJson, LayoutKeyOrderAndTrailingNewline) {
  Json j;
  j["zeta"] = 1;
  j["alpha"] = "x";
  j["list"] = Json::array({1, 2});
  j["empty_list"] = Json::array();
  j["empty_object"] = Json::object();
  j["nested"]["b"] = true;
  const std::string doc = reportText(j);
  expectValidJson(doc);
  EXPECT_EQ(doc,
            "{\n  \"zeta\": 1,\n  \"alpha\": \"x\",\n  \"list\": [\n    1,\n    2\n  ],\n  \"empty_list\": [],\n"
            "  \"empty_object\": {},\n  \"nested\": {\n    \"b\": true\n  }\n}\n");
  std::vector<std::string> keys;
  ASSERT_EQ(jsonError(doc, &keys), "");
  EXPECT_EQ(keys, (std::vector<std::string>{"zeta", "alpha", "list", "empty_list", "empty_object", "nested"}));
}

// A report number reads back as the double of its 10-significant-digit text, the precision of every
// report selfloc has written: before/after comparisons of runs compare equal values.
TEST(ReportJson, NumbersReadBackAsTheirTenDigitText) {
  for (const double v : {0.0, 0.25, 1.0 / 3.0, -2.0 / 7.0, 123456789.123456789, 1e-300, -1e300, 5e-324, 0.1 + 0.2,
                         std::numeric_limits<double>::max(), 12345678901234.0, 3.0}) {
    char text[32];
    std::snprintf(text, sizeof text, "%.10g", v);
    const std::string doc = reportText(Json::array({reportNumber(v)}));
    EXPECT_EQ(jsonError(doc), "") << doc;
    const Json back = Json::parse(doc);
    ASSERT_TRUE(back[0].is_number_float()) << doc;
    const double want = std::isfinite(std::strtod(text, nullptr)) ? std::strtod(text, nullptr) : v;
    EXPECT_EQ(back[0].get<double>(), want) << text << " vs " << doc;
  }
  // The largest double rounds up past the largest double at 10 digits: it is written as it is.
  EXPECT_EQ(Json::parse(reportText(reportNumber(std::numeric_limits<double>::max()))).get<double>(),
            std::numeric_limits<double>::max());
  EXPECT_EQ(reportNumber(1.0 / 3.0).dump(), "0.3333333333");
  EXPECT_EQ(reportNumber(0.5).dump(), "0.5");
}

TEST(ReportJson, NonFiniteNumbersBecomeNull) {
  Json j;
  j["nan"] = reportNumber(std::numeric_limits<double>::quiet_NaN());
  j["inf"] = reportNumber(std::numeric_limits<double>::infinity());
  j["minus_inf"] = reportNumber(-std::numeric_limits<double>::infinity());
  j["finite"] = reportNumber(0.25);
  const std::string doc = reportText(j);
  expectValidJson(doc);
  const Json back = Json::parse(doc);
  EXPECT_TRUE(back["nan"].is_null());
  EXPECT_TRUE(back["inf"].is_null());
  EXPECT_TRUE(back["minus_inf"].is_null());
  EXPECT_EQ(back["finite"].get<double>(), 0.25);
  EXPECT_TRUE(std::isnan(jsonNumber(doc, "nan")));
  EXPECT_EQ(jsonNumber(doc, "finite"), 0.25);
}

TEST(ReportJson, IntegersStayIntegers) {
  Json j = Json::array({std::numeric_limits<long long>::min(), std::numeric_limits<long long>::max(),
                        std::numeric_limits<std::size_t>::max(), 0, -17});
  const std::string doc = reportText(j);
  expectValidJson(doc);
  EXPECT_NE(doc.find("-9223372036854775808"), std::string::npos) << doc;
  EXPECT_NE(doc.find("18446744073709551615"), std::string::npos) << doc;
}

TEST(ReportJson, StringsDecodeToWhatWasWritten) {
  std::string nasty = "quote\" backslash\\ slash/ newline\n tab\t cr\r bell\a nul";
  nasty += '\0';
  nasty += " esc\x1b del\x7f unit\x1f bs\b ff\f end";
  const std::string utf8 = "caf\xc3\xa9 \xe2\x82\xac";  // passed through as UTF-8
  Json j;
  j[nasty] = nasty;
  j["utf8"] = utf8;
  j["arr"] = Json::array({nasty, ""});
  const std::string doc = reportText(j);
  // No raw control character inside the document except the layout's newlines.
  for (const char c : doc) {
    const auto u = static_cast<unsigned char>(c);
    EXPECT_TRUE(u >= 0x20 || c == '\n') << "raw control byte " << static_cast<int>(u);
  }
  EXPECT_NE(doc.find("caf\xc3\xa9"), std::string::npos) << "UTF-8 is not escaped";
  std::vector<std::string> strings;
  ASSERT_EQ(jsonError(doc, nullptr, &strings), "") << doc;
  expectValidJson(doc);
  // Decoding gives back exactly what was written: key, value, "utf8", utf8, "arr", nasty, "".
  ASSERT_EQ(strings.size(), 7u);
  EXPECT_EQ(strings[0], nasty);
  EXPECT_EQ(strings[1], nasty);
  EXPECT_EQ(strings[2], "utf8");
  EXPECT_EQ(strings[3], utf8);
  EXPECT_EQ(strings[5], nasty);
  EXPECT_EQ(strings[6], "");
}

// A file name that is not UTF-8 (Latin-1 "é") is written with U+FFFD in its place, not an exception.
TEST(ReportJson, BytesThatAreNotUtf8AreReplaced) {
  Json j;
  j["dataset"] = std::string("caf\xe9.log");
  const std::string doc = reportText(j);
  expectValidJson(doc);
  EXPECT_EQ(Json::parse(doc)["dataset"].get<std::string>(), "caf\xef\xbf\xbd.log");
}

}  // namespace
}  // namespace selfloc::test
