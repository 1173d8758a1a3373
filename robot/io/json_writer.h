#pragma once
// A small streaming JSON writer for reports (commas and nesting handled; NaN and infinities become
// null, since JSON has no such numbers).
#include <string>
#include <vector>

namespace selfloc {

class JsonWriter {
 public:
  JsonWriter& beginObject();
  JsonWriter& endObject();
  JsonWriter& beginArray();
  JsonWriter& endArray();
  JsonWriter& key(const std::string& k);
  JsonWriter& value(double v);
  JsonWriter& value(long long v);
  JsonWriter& value(int v) { return value(static_cast<long long>(v)); }
  JsonWriter& value(std::size_t v) { return value(static_cast<long long>(v)); }
  JsonWriter& value(bool v);
  JsonWriter& value(const std::string& v);
  JsonWriter& value(const char* v) { return value(std::string(v)); }
  template <class T>
  JsonWriter& field(const std::string& k, const T& v) { return key(k).value(v); }
  // The document so far, with a trailing newline once complete.
  std::string str() const;

 private:
  void separate();
  std::string out_;
  std::vector<bool> first_;  // per open container: nothing written in it yet
  bool after_key_ = false;
};

std::string jsonEscape(const std::string& s);

}  // namespace selfloc
