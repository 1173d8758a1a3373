// JsonWriter: nesting, commas, escaping, non-finite numbers, empty containers. Every document is
// checked with a strict recursive-descent JSON checker (RFC 8259) and, where python3 exists, with
// python's json module as an independent second opinion.
//
// The checker and the python helper are also used by pairs_protocol_test.cpp and cli_test.cpp (same
// executable); they declare the two functions below themselves.
#include "robot/io/json_writer.h"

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

// Strict JSON checker: returns "" when `text` is exactly one JSON value (surrounded by optional
// whitespace), otherwise a message with the byte offset. When the value is an object and `top_keys` is
// given, its keys (decoded) are appended in order. `strings`, when given, receives every decoded string
// (keys and values) in document order.
std::string jsonError(const std::string& text, std::vector<std::string>* top_keys = nullptr,
                      std::vector<std::string>* strings = nullptr);
// 0: python3's json.load accepts `text`; 1: it rejects it; -1: python3 is not available.
int pythonJsonCheck(const std::string& text);

namespace {

class Checker {
 public:
  Checker(const std::string& t, std::vector<std::string>* keys, std::vector<std::string>* strings)
      : t_(t), keys_(keys), strings_(strings) {}

  std::string run() {
    ws();
    if (!value(0)) return err_;
    ws();
    if (p_ != t_.size()) return fail("trailing characters"), err_;
    return "";
  }

 private:
  bool fail(const std::string& what) {
    if (err_.empty()) err_ = what + " at offset " + std::to_string(p_);
    return false;
  }
  void ws() {
    while (p_ < t_.size() && (t_[p_] == ' ' || t_[p_] == '\t' || t_[p_] == '\n' || t_[p_] == '\r')) ++p_;
  }
  bool eat(char c) {
    if (p_ < t_.size() && t_[p_] == c) return ++p_, true;
    return false;
  }
  bool value(int depth) {
    if (depth > 200) return fail("nesting too deep");
    if (p_ >= t_.size()) return fail("unexpected end");
    const char c = t_[p_];
    if (c == '{') return object(depth);
    if (c == '[') return array(depth);
    if (c == '"') {
      std::string s;
      return string(s);
    }
    if (c == '-' || (c >= '0' && c <= '9')) return number();
    for (const char* lit : {"true", "false", "null"}) {
      const std::string l(lit);
      if (t_.compare(p_, l.size(), l) == 0) return p_ += l.size(), true;
    }
    return fail(std::string("unexpected character '") + c + "'");
  }
  bool object(int depth) {
    ++p_;
    ws();
    if (eat('}')) return true;
    for (;;) {
      ws();
      std::string k;
      if (p_ >= t_.size() || t_[p_] != '"') return fail("expected a key");
      if (!string(k)) return false;
      if (depth == 0 && keys_) keys_->push_back(k);
      ws();
      if (!eat(':')) return fail("expected ':'");
      ws();
      if (!value(depth + 1)) return false;
      ws();
      if (eat('}')) return true;
      if (!eat(',')) return fail("expected ',' or '}'");
    }
  }
  bool array(int depth) {
    ++p_;
    ws();
    if (eat(']')) return true;
    for (;;) {
      ws();
      if (!value(depth + 1)) return false;
      ws();
      if (eat(']')) return true;
      if (!eat(',')) return fail("expected ',' or ']'");
    }
  }
  static int hex(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  }
  bool string(std::string& out) {
    ++p_;  // opening quote
    while (p_ < t_.size()) {
      const auto c = static_cast<unsigned char>(t_[p_]);
      if (c == '"') {
        ++p_;
        if (strings_) strings_->push_back(out);
        return true;
      }
      if (c < 0x20) return fail("raw control character in a string");
      if (c != '\\') {
        out += static_cast<char>(c);
        ++p_;
        continue;
      }
      if (++p_ >= t_.size()) return fail("unfinished escape");
      const char e = t_[p_++];
      switch (e) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          if (p_ + 4 > t_.size()) return fail("short \\u escape");
          unsigned cp = 0;
          for (int k = 0; k < 4; ++k) {
            const int h = hex(t_[p_++]);
            if (h < 0) return fail("bad hex digit in \\u escape");
            cp = cp * 16 + static_cast<unsigned>(h);
          }
          if (cp < 0x80) {
            out += static_cast<char>(cp);
          } else {  // enough for the checks here: keep the code point as UTF-8 (no surrogate pairing)
            if (cp < 0x800) {
              out += static_cast<char>(0xc0 | (cp >> 6));
            } else {
              out += static_cast<char>(0xe0 | (cp >> 12));
              out += static_cast<char>(0x80 | ((cp >> 6) & 0x3f));
            }
            out += static_cast<char>(0x80 | (cp & 0x3f));
          }
          break;
        }
        default: return fail(std::string("bad escape \\") + e);
      }
    }
    return fail("unterminated string");
  }
  bool digits() {
    const std::size_t s = p_;
    while (p_ < t_.size() && t_[p_] >= '0' && t_[p_] <= '9') ++p_;
    return p_ > s;
  }
  bool number() {
    eat('-');
    if (eat('0')) {
      if (p_ < t_.size() && t_[p_] >= '0' && t_[p_] <= '9') return fail("leading zero");
    } else if (!digits()) {
      return fail("expected digits");
    }
    if (eat('.') && !digits()) return fail("expected digits after '.'");
    if (eat('e') || eat('E')) {
      if (!eat('+')) eat('-');
      if (!digits()) return fail("expected exponent digits");
    }
    return true;
  }

  const std::string& t_;
  std::vector<std::string>* keys_;
  std::vector<std::string>* strings_;
  std::size_t p_ = 0;
  std::string err_;
};

}  // namespace

std::string jsonError(const std::string& text, std::vector<std::string>* top_keys,
                      std::vector<std::string>* strings) {
  return Checker(text, top_keys, strings).run();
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

// The document without whitespace outside strings (the writer's indentation is not under test).
std::string compact(const std::string& doc) {
  std::string o;
  bool in_string = false, escaped = false;
  for (const char c : doc) {
    if (in_string) {
      o += c;
      if (escaped) escaped = false;
      else if (c == '\\') escaped = true;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
      o += c;
    } else if (c != ' ' && c != '\n' && c != '\t' && c != '\r') {
      o += c;
    }
  }
  return o;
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

TEST(JsonWriter, EmptyObjectAndArray) {
  EXPECT_EQ(JsonWriter().beginObject().endObject().str(), "{}\n");
  EXPECT_EQ(JsonWriter().beginArray().endArray().str(), "[]\n");
  JsonWriter w;
  w.beginObject();
  w.key("o").beginObject().endObject();
  w.key("a").beginArray().endArray();
  w.key("aa").beginArray().beginArray().endArray().beginObject().endObject().endArray();
  w.endObject();
  expectValidJson(w.str());
  EXPECT_EQ(compact(w.str()), "{\"o\":{},\"a\":[],\"aa\":[[],{}]}");
}

TEST(JsonWriter, CommasBetweenMembersAndElements) {
  JsonWriter w;
  w.beginObject().field("a", 1).field("b", 2.5).field("c", true).field("d", false).field("e", "x");
  w.key("list").beginArray().value(1).value(2).value(3).endArray();
  w.field("last", std::size_t{7});
  w.endObject();
  const std::string doc = w.str();
  expectValidJson(doc);
  EXPECT_EQ(compact(doc), "{\"a\":1,\"b\":2.5,\"c\":true,\"d\":false,\"e\":\"x\",\"list\":[1,2,3],\"last\":7}");
  std::vector<std::string> keys;
  EXPECT_EQ(jsonError(doc, &keys), "");
  EXPECT_EQ(keys, (std::vector<std::string>{"a", "b", "c", "d", "e", "list", "last"}));
}

TEST(JsonWriter, DeepNesting) {
  JsonWriter w;
  w.beginObject();
  w.key("level1").beginObject();
  w.key("level2").beginArray();
  for (int k = 0; k < 3; ++k) {
    w.beginObject().field("k", k);
    w.key("inner").beginArray().value(k).beginArray().value("deep").endArray().endArray();
    w.endObject();
  }
  w.endArray();
  w.field("after", "array");
  w.endObject();
  w.field("top", -1);
  w.endObject();
  const std::string doc = w.str();
  expectValidJson(doc);
  EXPECT_EQ(compact(doc),
            "{\"level1\":{\"level2\":[{\"k\":0,\"inner\":[0,[\"deep\"]]},{\"k\":1,\"inner\":[1,[\"deep\"]]},"
            "{\"k\":2,\"inner\":[2,[\"deep\"]]}],\"after\":\"array\"},\"top\":-1}");
}

TEST(JsonWriter, TopLevelArrayOfObjects) {
  JsonWriter w;
  w.beginArray();
  w.beginObject().field("i", 0).endObject();
  w.beginObject().endObject();
  w.value("s");
  w.endArray();
  expectValidJson(w.str());
  EXPECT_EQ(compact(w.str()), "[{\"i\":0},{},\"s\"]");
}

TEST(JsonWriter, StrEndsWithNewlineOnlyWhenComplete) {
  JsonWriter w;
  w.beginObject().field("a", 1);
  EXPECT_FALSE(w.str().ends_with("\n"));
  w.endObject();
  EXPECT_TRUE(w.str().ends_with("}\n"));
}

TEST(JsonWriter, EscapesQuotesBackslashesAndControlCharacters) {
  std::string nasty = "quote\" backslash\\ slash/ newline\n tab\t cr\r bell\a nul";
  nasty += '\0';
  nasty += " esc\x1b del\x7f unit\x1f bs\b ff\f end";
  const std::string utf8 = "caf\xc3\xa9 \xe2\x82\xac";  // passed through as UTF-8
  JsonWriter w;
  w.beginObject().field(nasty, nasty).field("utf8", utf8);
  w.key("arr").beginArray().value(nasty).value("").endArray();
  w.endObject();
  const std::string doc = w.str();
  // No raw control character inside the document except the writer's own newlines.
  for (const char c : doc) {
    const auto u = static_cast<unsigned char>(c);
    EXPECT_TRUE(u >= 0x20 || c == '\n') << "raw control byte " << static_cast<int>(u);
  }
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

TEST(JsonWriter, JsonEscapeForms) {
  EXPECT_EQ(jsonEscape(""), "\"\"");
  EXPECT_EQ(jsonEscape("a\"b"), "\"a\\\"b\"");
  EXPECT_EQ(jsonEscape("a\\b"), "\"a\\\\b\"");
  EXPECT_EQ(jsonEscape("\n\t\r"), "\"\\n\\t\\r\"");
  EXPECT_EQ(jsonEscape(std::string("\x01", 1)), "\"\\u0001\"");
  EXPECT_EQ(jsonEscape(std::string(1, '\0')), "\"\\u0000\"");
  EXPECT_EQ(jsonEscape("\x1f"), "\"\\u001f\"");
}

TEST(JsonWriter, NonFiniteNumbersBecomeNull) {
  JsonWriter w;
  w.beginObject()
      .field("nan", std::numeric_limits<double>::quiet_NaN())
      .field("inf", std::numeric_limits<double>::infinity())
      .field("minus_inf", -std::numeric_limits<double>::infinity())
      .field("finite", 0.25);
  w.key("arr").beginArray().value(std::nan("")).value(1.0).endArray();
  w.endObject();
  const std::string doc = w.str();
  expectValidJson(doc);
  EXPECT_EQ(compact(doc), "{\"nan\":null,\"inf\":null,\"minus_inf\":null,\"finite\":0.25,\"arr\":[null,1]}");
}

TEST(JsonWriter, NumbersAreValidJsonNumbers) {
  JsonWriter w;
  w.beginArray();
  for (const double v : {0.0, -0.0, 1e-300, -1e300, 123456789.123456789, 1.0 / 3.0, 5e-324,
                         std::numeric_limits<double>::max(), -2.5})
    w.value(v);
  w.value(std::numeric_limits<long long>::min()).value(std::numeric_limits<long long>::max());
  w.value(0).value(-17);
  w.endArray();
  expectValidJson(w.str());
}

}  // namespace
}  // namespace selfloc::test
