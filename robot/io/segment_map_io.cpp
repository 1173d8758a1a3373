#include "robot/io/segment_map_io.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string_view>

#include "engine/error.h"
#include "robot/io/atomic_file.h"
#include "robot/io/line_reader.h"

namespace selfloc {
namespace {

constexpr const char* kFieldNames[4] = {"ax", "ay", "bx", "by"};
constexpr std::string_view kHeaderPrefix = "# selfloc segment map v";

bool isBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && isBlank(s.front())) s.remove_prefix(1);
  while (!s.empty() && isBlank(s.back())) s.remove_suffix(1);
  return s;
}

// A whole token as a number; a leading '+' is allowed (people write it, from_chars refuses it).
bool parseNumber(std::string_view token, double& v) {
  if (token.size() > 1 && token[0] == '+' && token[1] != '-' && token[1] != '+') token.remove_prefix(1);
  const char* end = token.data() + token.size();
  const auto r = std::from_chars(token.data(), end, v);
  return r.ec == std::errc() && r.ptr == end && !token.empty();
}

std::string quoted(std::string_view token) {
  constexpr std::size_t kMaxShown = 40;  // a garbage token may be huge; the message need not be
  std::string s = "'";
  s.append(token.substr(0, kMaxShown));
  if (token.size() > kMaxShown) s += "...";
  return s + "'";
}

// Index of the first byte no text file holds (a control byte other than blanks), or npos.
std::size_t findControlByte(std::string_view line) {
  for (std::size_t i = 0; i < line.size(); ++i) {
    const auto c = static_cast<unsigned char>(line[i]);
    if ((c < 0x20 && !isBlank(static_cast<char>(c))) || c == 0x7f) return i;
  }
  return std::string_view::npos;
}

// The four printed coordinates of a segment, as readSegmentMap will see them.
void formatLine(const Segment& s, char (&buf)[160], double (&printed)[4]) {
  std::snprintf(buf, sizeof buf, "%.6f %.6f %.6f %.6f\n", s.a.x(), s.a.y(), s.b.x(), s.b.y());
  const char* p = buf;
  const char* end = buf + std::strlen(buf);
  for (double& v : printed) {
    while (p < end && *p == ' ') ++p;
    p = std::from_chars(p, end, v).ptr;
  }
}

}  // namespace

std::string formatSegmentMap(const std::vector<Segment>& segments, const std::string& comment) {
  if (segments.empty()) throw InvalidArgument("cannot write a segment map without segments");
  std::string out = std::string(kSegmentMapHeader) + "\n";
  if (!comment.empty()) {
    std::istringstream lines(comment);
    for (std::string line; std::getline(lines, line);) out += "# " + line + "\n";
  }
  out.reserve(out.size() + segments.size() * 48);
  char buf[160];
  double v[4];
  for (std::size_t k = 0; k < segments.size(); ++k) {
    const Segment& s = segments[k];
    if (!std::isfinite(s.a.x()) || !std::isfinite(s.a.y()) || !std::isfinite(s.b.x()) || !std::isfinite(s.b.y()))
      throw InvalidArgument("segment map: segment " + std::to_string(k) + " has a non-finite coordinate");
    formatLine(s, buf, v);
    if (v[0] == v[2] && v[1] == v[3])
      throw InvalidArgument("segment map: segment " + std::to_string(k) +
                            " has zero length at the printed precision (1e-6 m)");
    out += buf;
  }
  return out;
}

void writeSegmentMap(const std::string& path, const std::vector<Segment>& segments, const std::string& comment) {
  writeFileAtomically(path, formatSegmentMap(segments, comment));
}

std::vector<Segment> readSegmentMap(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw IoError("cannot read segment map " + path + ": is a directory");
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open segment map " + path + ": " + std::strerror(errno != 0 ? errno : ENOENT));
  std::vector<Segment> out;
  BoundedLineReader lines(in, path);
  for (std::string text; lines.next(text);) {
    const std::string_view line(text);
    const std::size_t number = lines.lineNumber();
    if (const std::size_t bad = findControlByte(line); bad != std::string_view::npos) {
      char code[8];
      std::snprintf(code, sizeof code, "0x%02x", static_cast<unsigned>(static_cast<unsigned char>(line[bad])));
      throw ParseError(path, number, std::string("binary data (control byte ") + code + " at column " +
                                         std::to_string(bad + 1) + "): not a segment map");
    }
    if (number == 1) {
      const std::string_view header = trim(line);
      if (header == kSegmentMapHeader) continue;
      if (header.starts_with(kHeaderPrefix))
        throw ParseError(path, 1, "unsupported segment map version " + quoted(header.substr(kHeaderPrefix.size())) +
                                      " (this reader knows v1)");
      throw ParseError(path, 1, "missing header: the first line must be '" + std::string(kSegmentMapHeader) + "'");
    }
    std::string_view body = line.substr(0, std::min(line.find('#'), line.size()));
    std::string_view fields[4];
    std::size_t count = 0;
    for (body = trim(body); !body.empty(); body = trim(body)) {
      std::size_t k = 0;
      while (k < body.size() && !isBlank(body[k])) ++k;
      if (count < 4) fields[count] = body.substr(0, k);
      ++count;
      body.remove_prefix(k);
    }
    if (count == 0) continue;
    if (count != 4)
      throw ParseError(path, number, "expected 4 fields (ax ay bx by), got " + std::to_string(count));
    double v[4];
    for (int k = 0; k < 4; ++k) {
      if (!parseNumber(fields[k], v[k]))
        throw ParseError(path, number, std::string("field ") + kFieldNames[k] + " " + quoted(fields[k]) +
                                           " is not a number");
      if (!std::isfinite(v[k]))
        throw ParseError(path, number, std::string("field ") + kFieldNames[k] + " " + quoted(fields[k]) +
                                           " is not finite");
    }
    if (v[0] == v[2] && v[1] == v[3])
      throw ParseError(path, number, "zero-length segment (a = b): a segment map needs a direction on every line");
    out.push_back({Vec2(v[0], v[1]), Vec2(v[2], v[3])});
  }
  if (in.bad()) throw IoError("cannot read segment map " + path + ": " + std::strerror(errno));
  if (!lines.anyByte())
    throw ParseError(path, 0, "empty file (expected the header '" + std::string(kSegmentMapHeader) + "')");
  if (out.empty()) throw ParseError(path, 0, "no segments (an empty segment map)");
  return out;
}

}  // namespace selfloc
