// CARMEN log reader and writer (FLASER, ODOM, PARAM), plain or gzip.
//
// Reading streams the file through zlib (gzread decompresses gzip and passes plain files through), splits
// it into lines in a growing buffer (so a line of any length works), and parses fields with
// std::from_chars: no iostreams, no per-field allocation. The validity limits of the scans depend on the
// largest range in the whole file, so they are applied once the last line has been read.
#include "sensors/laser/carmen_log.h"

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <span>
#include <string_view>
#include <system_error>
#include <vector>

#include "engine/error.h"

namespace selfloc::laser {
namespace {

constexpr std::size_t kMaxSkippedMessages = 100;
// FLASER fields after the ranges that must be numbers: x y theta odom_x odom_y odom_theta ipc_ts.
constexpr std::size_t kFlaserTail = 7;
// ODOM fields that must be numbers: x y theta tv rv accel ipc_ts.
constexpr std::size_t kOdomNumeric = 7;

// ---------------------------------------------------------------------------------------------------
// Line source

// True when bytes that are not another gzip member follow the last member of the gzip file `path`.
// gzread stops silently at such bytes, so a log with junk appended (or two files glued together)
// would read as if it ended there: inflate the raw file once more, member by member, to tell.
bool gzipHasTrailingJunk(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return false;
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 16) != Z_OK) {
    std::fclose(f);
    return false;
  }
  std::vector<unsigned char> in(1u << 16), out(1u << 16);
  bool junk = false, ended = false;
  for (;;) {
    if (zs.avail_in == 0) {
      const std::size_t got = std::fread(in.data(), 1, in.size(), f);
      if (got == 0) break;
      zs.next_in = in.data();
      zs.avail_in = static_cast<uInt>(got);
    }
    if (ended) {  // more bytes after a member: they must be a gzip member too
      inflateReset(&zs);
      ended = false;
    }
    zs.next_out = out.data();
    zs.avail_out = static_cast<uInt>(out.size());
    const int ret = inflate(&zs, Z_NO_FLUSH);
    if (ret == Z_STREAM_END) ended = true;
    else if (ret != Z_OK && ret != Z_BUF_ERROR) {
      junk = true;
      break;
    }
  }
  inflateEnd(&zs);
  std::fclose(f);
  return junk;
}

// Reads a plain or gzip file line by line. Lines are returned without '\n'; they stay valid until the
// next call. zlib's errors are turned into IoError (the OS failed) or ParseError (the gzip stream is
// corrupt or truncated), so a damaged file is reported rather than silently cut short.
class LineReader {
 public:
  LineReader(const std::string& path, std::size_t max_line) : path_(path), max_line_(max_line) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) throw IoError("cannot read CARMEN log " + path + ": is a directory");
    file_ = gzopen(path.c_str(), "rb");
    if (file_ == nullptr) {
      throw IoError("cannot open CARMEN log " + path + ": " + std::strerror(errno != 0 ? errno : ENOENT));
    }
    gzbuffer(file_, 1u << 17);
    buffer_.resize(1u << 18);
  }
  ~LineReader() { gzclose(file_); }
  LineReader(const LineReader&) = delete;
  LineReader& operator=(const LineReader&) = delete;

  bool next(std::string_view& line) {
    for (;;) {
      const char* base = buffer_.data();
      if (const void* nl = std::memchr(base + search_from_, '\n', end_ - search_from_)) {
        const std::size_t pos = static_cast<const char*>(nl) - base;
        if (pos - begin_ > max_line_) tooLong();
        line = std::string_view(base + begin_, pos - begin_);
        begin_ = search_from_ = pos + 1;
        ++line_;
        return true;
      }
      search_from_ = end_;
      if (end_ - begin_ > max_line_) tooLong();
      if (eof_) {
        if (begin_ == end_) return false;
        line = std::string_view(base + begin_, end_ - begin_);  // last line without a newline
        begin_ = search_from_ = end_;
        ++line_;
        return true;
      }
      fill();
    }
  }

  // 1-based number of the line last returned by next().
  std::size_t lineNumber() const { return line_; }

 private:
  // Moves the unfinished line to the front, grows the buffer if that line fills it, reads more.
  void fill() {
    const std::size_t pending = end_ - begin_;
    if (begin_ > 0) {
      std::memmove(buffer_.data(), buffer_.data() + begin_, pending);
      search_from_ -= begin_;
      begin_ = 0;
      end_ = pending;
    }
    if (end_ == buffer_.size()) buffer_.resize(buffer_.size() * 2);
    const std::size_t room = std::min<std::size_t>(buffer_.size() - end_, 1u << 30);
    const int got = gzread(file_, buffer_.data() + end_, static_cast<unsigned>(room));
    if (got < 0) throwStreamError();
    if (got == 0) {
      eof_ = true;
      // gzread reports a gzip stream cut short as a plain end of file; the error is only in gzerror.
      int errnum = Z_OK;
      gzerror(file_, &errnum);
      if (errnum != Z_OK) throwStreamError();
      if (gzdirect(file_) == 0 && gzipHasTrailingJunk(path_))
        throw ParseError(path_, 0, "trailing data after the end of the gzip stream (not a gzip member)");
    }
    end_ += static_cast<std::size_t>(got);
  }

  [[noreturn]] void tooLong() {
    throw ParseError(path_, line_ + 1,
                     "line longer than max_line_bytes = " + std::to_string(max_line_) + " bytes (no newline within it)");
  }

  [[noreturn]] void throwStreamError() {
    const int saved_errno = errno;
    int errnum = Z_OK;
    const char* message = gzerror(file_, &errnum);
    if (errnum == Z_ERRNO) throw IoError("cannot read CARMEN log " + path_ + ": " + std::strerror(saved_errno));
    const std::string what = errnum == Z_BUF_ERROR ? "truncated gzip stream (unexpected end of file)"
                                                   : std::string("corrupt gzip stream: ") + message;
    throw ParseError(path_, line_ + 1, what);
  }

  std::string path_;
  std::size_t max_line_;
  gzFile file_ = nullptr;
  std::string buffer_;
  std::size_t begin_ = 0;        // start of the current (unfinished) line
  std::size_t search_from_ = 0;  // bytes before this are known to hold no '\n'
  std::size_t end_ = 0;          // end of the data in buffer_
  bool eof_ = false;
  std::size_t line_ = 0;
};

// ---------------------------------------------------------------------------------------------------
// Fields and numbers

bool isFieldSeparator(char c) { return c == ' ' || c == '\t' || c == '\r'; }

void splitFields(std::string_view line, std::vector<std::string_view>& fields) {
  fields.clear();
  std::size_t i = 0;
  const std::size_t n = line.size();
  while (i < n) {
    while (i < n && isFieldSeparator(line[i])) ++i;
    const std::size_t start = i;
    while (i < n && !isFieldSeparator(line[i])) ++i;
    if (i > start) fields.push_back(line.substr(start, i - start));
  }
}

bool isBlank(std::string_view line) {
  return std::all_of(line.begin(), line.end(), [](char c) { return isFieldSeparator(c); });
}

// Index of the first byte no text log contains (a control byte other than tab and CR), or npos.
std::size_t findControlByte(std::string_view line) {
  for (std::size_t i = 0; i < line.size(); ++i) {
    const auto c = static_cast<unsigned char>(line[i]);
    if ((c < 0x20 && c != '\t' && c != '\r') || c == 0x7f) return i;
  }
  return std::string_view::npos;
}

// A whole field as a double. from_chars rejects a leading '+', which C printf-style writers may emit.
// NaN and infinities parse (as from_chars accepts them) so the caller can name them precisely.
bool parseDouble(std::string_view field, double& value) {
  if (field.size() > 1 && field[0] == '+' && field[1] != '-' && field[1] != '+') field.remove_prefix(1);
  const char* end = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(field.data(), end, value);
  return ec == std::errc() && ptr == end;
}

bool parseCount(std::string_view field, std::size_t& value) {
  const char* end = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(field.data(), end, value);
  return ec == std::errc() && ptr == end;
}

// Parses the fields as doubles up to the first one that is not a number; returns how many parsed.
std::size_t parseLeadingNumbers(std::span<const std::string_view> fields, std::vector<double>& values) {
  values.clear();
  for (const std::string_view f : fields) {
    double v = 0.0;
    if (!parseDouble(f, v)) break;
    values.push_back(v);
  }
  return values.size();
}

std::string quoted(std::string_view field) {
  constexpr std::size_t kMaxShown = 40;  // a garbage field may be huge; the message need not be
  std::string s = "'";
  s.append(field.substr(0, kMaxShown));
  if (field.size() > kMaxShown) s += "...";
  return s + "'";
}

std::string formatNumber(double v) {
  std::array<char, 64> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), res.ptr);
}

// ---------------------------------------------------------------------------------------------------
// Line parsers. They throw ParseError for the line at hand; readCarmenLog decides whether to skip.

struct LineContext {
  const std::string& path;
  std::size_t line;
  std::size_t max_rays = std::numeric_limits<std::size_t>::max();
};

[[noreturn]] void fail(const LineContext& ctx, const std::string& message) {
  throw ParseError(ctx.path, ctx.line, message);
}

// Human name of the i-th field after n on a FLASER line with n rays.
std::string flaserFieldName(std::size_t i, std::size_t n) {
  static constexpr std::array<const char*, kFlaserTail> kTail = {
      "x", "y", "theta", "odom_x", "odom_y", "odom_theta", "ipc timestamp"};
  if (i < n) return "range " + std::to_string(i + 1) + " of " + std::to_string(n);
  if (i - n < kTail.size()) return kTail[i - n];
  return "field after the ipc timestamp";
}

// The numeric part of a FLASER line ends where the host name starts. Comparing where it ends with where n
// says it should tells a wrong ray count from a truncated line from a stray word in the numbers.
void checkFlaserLayout(const LineContext& ctx, std::span<const std::string_view> rest, std::size_t n,
                       std::size_t numeric) {
  const std::size_t m = rest.size();
  // A corrupt n near SIZE_MAX must not wrap around; no line can hold more fields than it has.
  const std::size_t need = n > m ? std::numeric_limits<std::size_t>::max() : n + kFlaserTail;
  const bool has_host = numeric < m;
  // Host followed by at most the logger timestamp (a number).
  double unused = 0.0;
  const bool host_in_place = has_host && (m - numeric == 1 || (m - numeric == 2 && parseDouble(rest[m - 1], unused)));
  if (numeric == need) {
    if (!has_host) return;  // host and logger timestamp missing: accepted (some writers omit them)
    if (m - numeric == 1) return;
    if (m - numeric == 2) {
      if (host_in_place) return;
      fail(ctx, "non-numeric logger timestamp " + quoted(rest[m - 1]));
    }
    fail(ctx, "unexpected extra fields after the logger timestamp (" + std::to_string(m - numeric - 2) + " more)");
  }
  // The numbers ran past the ipc timestamp: n is smaller than the number of ranges on the line.
  if (numeric > need) {
    fail(ctx, "ray count mismatch: n = " + std::to_string(n) + " but the line has " +
                  std::to_string(numeric - kFlaserTail) + " ranges");
  }
  // A word in the middle of the numbers (not where the host goes) is a bad value, not a short line.
  if (has_host && !host_in_place) {
    fail(ctx, "non-numeric field " + quoted(rest[numeric]) + " where " + flaserFieldName(numeric, n) +
                  " is expected (field " + std::to_string(numeric + 3) + ")");
  }
  // The numbers stop early. Followed by a host name the line is complete and simply has fewer ranges than
  // n says; without one it was cut off.
  if (has_host && numeric >= kFlaserTail + 2) {
    fail(ctx, "ray count mismatch: n = " + std::to_string(n) + " but the line has " +
                  std::to_string(numeric - kFlaserTail) + " ranges");
  }
  fail(ctx, "truncated FLASER line: n = " + std::to_string(n) + " needs " + std::to_string(n) +
                " ranges, 6 pose values and the ipc timestamp after n, found " + std::to_string(numeric) +
                " numeric fields");
}

// FLASER n r_1 .. r_n x y theta odom_x odom_y odom_theta ipc_ts [host [logger_ts]]
LogScan parseFlaser(const LineContext& ctx, std::span<const std::string_view> fields, std::vector<double>& values) {
  if (fields.size() < 2) fail(ctx, "truncated FLASER line: no ray count");
  std::size_t n = 0;
  if (!parseCount(fields[1], n)) fail(ctx, "ray count n is not a non-negative integer: " + quoted(fields[1]));
  if (n < 2) fail(ctx, "ray count n = " + std::to_string(n) + ": a 180 degree fan needs at least 2 rays");
  if (n > ctx.max_rays)
    fail(ctx, "ray count n = " + std::to_string(n) + " is more than max_rays = " + std::to_string(ctx.max_rays));
  const auto rest = fields.subspan(2);
  // Nothing is sized by n before the layout check, so a corrupt huge n costs nothing.
  const std::size_t numeric = parseLeadingNumbers(rest, values);
  checkFlaserLayout(ctx, rest, n, numeric);

  for (std::size_t k = 0; k < n; ++k) {
    const double r = values[k];
    if (std::isnan(r)) fail(ctx, flaserFieldName(k, n) + " is NaN");
    if (std::isinf(r)) fail(ctx, flaserFieldName(k, n) + " is infinite");
    if (r < 0.0) fail(ctx, flaserFieldName(k, n) + " is negative (" + formatNumber(r) + ")");
  }
  for (std::size_t i = n; i < n + kFlaserTail; ++i) {
    if (!std::isfinite(values[i])) fail(ctx, flaserFieldName(i, n) + " is not finite (" + quoted(rest[i]) + ")");
  }

  LogScan s;
  s.scan.ranges.assign(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(n));
  setCarmenFan(s.scan, n);
  s.pose = Pose2(values[n], values[n + 1], values[n + 2]);
  s.odom = Pose2(values[n + 3], values[n + 4], values[n + 5]);
  s.stamp = values[n + 6];
  s.scan.stamp = s.stamp;
  s.line = ctx.line;
  return s;
}

// ODOM x y theta tv rv accel ipc_ts [host [logger_ts]]
OdomReading parseOdom(const LineContext& ctx, std::span<const std::string_view> fields, std::vector<double>& values) {
  static constexpr std::array<const char*, kOdomNumeric> kNames = {"x",  "y",     "theta",        "tv",
                                                                    "rv", "accel", "ipc timestamp"};
  const auto rest = fields.subspan(1);
  const std::size_t numeric = parseLeadingNumbers(rest, values);
  if (numeric < kOdomNumeric) {
    // A word where the host would sit means the numbers simply ran out; anywhere else it is a bad value.
    if (rest.size() - numeric <= 2) {
      fail(ctx, "truncated ODOM line: expected 7 numeric fields (x y theta tv rv accel ipc_ts), found " +
                    std::to_string(numeric));
    }
    fail(ctx, "non-numeric field " + quoted(rest[numeric]) + " where ODOM " + kNames[numeric] +
                  " is expected (field " + std::to_string(numeric + 2) + ")");
  }
  if (rest.size() > kOdomNumeric + 2) {
    fail(ctx, "unexpected extra fields on ODOM line (" + std::to_string(rest.size()) + " fields after ODOM, at most 9)");
  }
  for (std::size_t i = 0; i < kOdomNumeric; ++i) {
    if (!std::isfinite(values[i])) fail(ctx, std::string("ODOM ") + kNames[i] + " is not finite (" + quoted(rest[i]) + ")");
  }
  OdomReading o;
  o.odom = Pose2(values[0], values[1], values[2]);
  o.tv = values[3];
  o.rv = values[4];
  o.accel = values[5];
  o.stamp = values[6];
  o.line = ctx.line;
  return o;
}

// PARAM name value [ipc_ts host logger_ts]. Only the parameters selfloc uses are interpreted; the others
// may hold any text (paths, words, several tokens).
void parseParam(const LineContext& ctx, std::span<const std::string_view> fields, CarmenLog& log) {
  if (fields.size() < 3) fail(ctx, "truncated PARAM line: expected a name and a value");
  const std::string_view name = fields[1];
  const bool is_offset = name == "robot_frontlaser_offset";
  const bool is_max_range = name == "robot_front_laser_max" || name == "laser_front_laser_max_range";
  if (!is_offset && !is_max_range) return;
  double v = 0.0;
  if (!parseDouble(fields[2], v) || !std::isfinite(v)) {
    fail(ctx, "PARAM " + std::string(name) + ": value " + quoted(fields[2]) + " is not a finite number");
  }
  if (is_offset) log.frontlaser_offset = v;
  if (is_max_range) log.max_range = v;
}

struct ParseScratch {
  std::vector<std::string_view> fields;
  std::vector<double> values;
};

void parseLine(const LineContext& ctx, std::string_view line, CarmenLog& log, ParseScratch& scratch) {
  if (const std::size_t bad = findControlByte(line); bad != std::string_view::npos) {
    char code[8];
    std::snprintf(code, sizeof code, "0x%02x", static_cast<unsigned>(static_cast<unsigned char>(line[bad])));
    fail(ctx, std::string("binary data (control byte ") + code + " at column " + std::to_string(bad + 1) + ")");
  }
  splitFields(line, scratch.fields);
  if (scratch.fields.empty()) return;
  const std::span<const std::string_view> fields(scratch.fields);
  const std::string_view type = fields[0];
  if (type == "FLASER") {
    LogScan s = parseFlaser(ctx, fields, scratch.values);
    for (const double r : s.scan.ranges) log.largest_range = std::max(log.largest_range, r);
    log.scans.push_back(std::move(s));
  } else if (type == "ODOM") {
    log.odom.push_back(parseOdom(ctx, fields, scratch.values));
  } else if (type == "PARAM") {
    parseParam(ctx, fields, log);
  }
  // Comments (#...), NEFF, RLASER, TRUEPOS, SYNC and any other message type: not used.
}

void checkReadOptions(const ReadOptions& o) {
  if (o.max_line_bytes < 64 || o.max_rays < 2)
    throw InvalidArgument("ReadOptions::max_line_bytes must be >= 64 and max_rays >= 2, got " +
                          std::to_string(o.max_line_bytes) + " and " + std::to_string(o.max_rays));
  if (!(std::isfinite(o.range_min) && o.range_min >= 0.0)) {
    throw InvalidArgument("ReadOptions::range_min must be finite and >= 0, got " + formatNumber(o.range_min));
  }
  if (!(o.range_max > o.range_min)) {
    throw InvalidArgument("ReadOptions::range_max must exceed range_min, got " + formatNumber(o.range_max));
  }
  if (!(std::isfinite(o.max_range_fraction) && o.max_range_fraction > 0.0)) {
    throw InvalidArgument("ReadOptions::max_range_fraction must be finite and > 0, got " +
                          formatNumber(o.max_range_fraction));
  }
}

// Limits and laser offset apply to every scan, and both are known only at the end of the file.
void finishScans(CarmenLog& log, const ReadOptions& o) {
  const double range_max = std::min(o.range_max, o.max_range_fraction * log.largest_range);
  const Pose2 offset(log.frontlaser_offset, 0.0, 0.0);
  for (LogScan& s : log.scans) {
    s.scan.range_min = o.range_min;
    s.scan.range_max = range_max;
    s.scan.laser_offset = offset;
  }
}

// ---------------------------------------------------------------------------------------------------
// Writing

void appendFixed(std::string& out, double v, int decimals) {
  std::array<char, 400> buf{};  // room for the widest fixed-notation double
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::fixed, decimals);
  out.append(buf.data(), res.ptr);
}

void appendPose(std::string& out, const Pose2& p) {
  for (const double v : {p.x, p.y, p.theta}) {
    out += ' ';
    appendFixed(out, v, 6);
  }
}

void requireFinite(double v, const std::string& what) {
  if (!std::isfinite(v)) throw InvalidArgument("writeCarmenLog: " + what + " is not finite");
}

void requireFinite(const Pose2& p, const std::string& what) {
  requireFinite(p.x, what + " x");
  requireFinite(p.y, what + " y");
  requireFinite(p.theta, what + " theta");
}

// Rejects what the reader would reject, before any byte is written.
void checkWritable(const std::string& path, const CarmenLog& log) {
  if (path.empty()) throw InvalidArgument("writeCarmenLog: empty path");
  requireFinite(log.frontlaser_offset, "frontlaser_offset");
  if (log.max_range) requireFinite(*log.max_range, "max_range");
  for (std::size_t i = 0; i < log.scans.size(); ++i) {
    const LogScan& s = log.scans[i];
    const std::string name = "scan " + std::to_string(i);
    if (s.scan.ranges.size() < 2) throw InvalidArgument("writeCarmenLog: " + name + " has fewer than 2 rays");
    for (const double r : s.scan.ranges) {
      if (!(std::isfinite(r) && r >= 0.0)) {
        throw InvalidArgument("writeCarmenLog: " + name + " has a range that is negative or not finite");
      }
    }
    requireFinite(s.pose, name + " pose");
    requireFinite(s.odom, name + " odom");
    requireFinite(s.stamp, name + " stamp");
  }
  for (std::size_t i = 0; i < log.odom.size(); ++i) {
    const OdomReading& o = log.odom[i];
    const std::string name = "odom reading " + std::to_string(i);
    requireFinite(o.odom, name);
    requireFinite(o.tv, name + " tv");
    requireFinite(o.rv, name + " rv");
    requireFinite(o.accel, name + " accel");
    requireFinite(o.stamp, name + " stamp");
  }
}

void appendOdomLine(std::string& out, const Pose2& odom, double tv, double rv, double accel, double stamp) {
  out += "ODOM";
  appendPose(out, odom);
  for (const double v : {tv, rv, accel, stamp}) {
    out += ' ';
    appendFixed(out, v, 6);
  }
  out += " selfloc ";
  appendFixed(out, stamp, 6);
  out += '\n';
}

void appendFlaserLine(std::string& out, const LogScan& s) {
  out += "FLASER ";
  out += std::to_string(s.scan.ranges.size());
  for (const double r : s.scan.ranges) {
    out += ' ';
    appendFixed(out, r, 3);  // millimetres: the resolution of the lasers in these logs
  }
  appendPose(out, s.pose);
  appendPose(out, s.odom);
  out += ' ';
  appendFixed(out, s.stamp, 6);
  out += " selfloc ";
  appendFixed(out, s.stamp, 6);
  out += '\n';
}

std::string formatLog(const CarmenLog& log) {
  std::string out;
  out.reserve(64 + log.scans.size() * 2048 + log.odom.size() * 96);
  out += "# CARMEN log written by selfloc\n";
  out += "# message formats defined: PARAM ODOM FLASER\n";
  out += "# FLASER num_readings [range_readings] x y theta odom_x odom_y odom_theta ipc_timestamp ipc_hostname "
         "logger_timestamp\n";
  out += "PARAM robot_frontlaser_offset ";
  appendFixed(out, log.frontlaser_offset, 6);
  out += " nohost 0\n";
  if (log.max_range) {
    out += "PARAM robot_front_laser_max ";
    appendFixed(out, *log.max_range, 6);
    out += " nohost 0\n";
  }
  if (log.odom.empty()) {
    // No ODOM stream: give each scan the ODOM line its own odometry pose implies, so replay has odometry.
    for (const LogScan& s : log.scans) {
      appendOdomLine(out, s.odom, 0.0, 0.0, 0.0, s.stamp);
      appendFlaserLine(out, s);
    }
    return out;
  }
  // Merge by stamp, each stream in its own order; on equal stamps the ODOM line comes first, as a robot's
  // odometry is published before the scan it is attached to.
  std::size_t i = 0, j = 0;
  while (i < log.scans.size() || j < log.odom.size()) {
    if (j < log.odom.size() && (i == log.scans.size() || log.odom[j].stamp <= log.scans[i].stamp)) {
      const OdomReading& o = log.odom[j++];
      appendOdomLine(out, o.odom, o.tv, o.rv, o.accel, o.stamp);
    } else {
      appendFlaserLine(out, log.scans[i++]);
    }
  }
  return out;
}

bool endsWith(const std::string& s, std::string_view suffix) {
  return s.size() >= suffix.size() && std::string_view(s).substr(s.size() - suffix.size()) == suffix;
}

[[noreturn]] void throwWriteError(const std::string& tmp, const std::string& what) {
  std::remove(tmp.c_str());
  throw IoError(what);
}

void writePlainFile(const std::string& tmp, const std::string& text) {
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) throw IoError("cannot create " + tmp + ": " + std::strerror(errno));
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const int saved_errno = errno;
  if (std::fclose(f) != 0 || !ok) throwWriteError(tmp, "cannot write " + tmp + ": " + std::strerror(saved_errno));
}

void writeGzipFile(const std::string& tmp, const std::string& text) {
  gzFile f = gzopen(tmp.c_str(), "wb");
  if (f == nullptr) throw IoError("cannot create " + tmp + ": " + std::strerror(errno));
  bool ok = true;
  for (std::size_t done = 0; ok && done < text.size();) {
    const unsigned chunk = static_cast<unsigned>(std::min<std::size_t>(text.size() - done, 1u << 30));
    ok = gzwrite(f, text.data() + done, chunk) == static_cast<int>(chunk);
    done += chunk;
  }
  const int saved_errno = errno;
  if (gzclose(f) != Z_OK || !ok) throwWriteError(tmp, "cannot write " + tmp + ": " + std::strerror(saved_errno));
}

// Flushes the finished temporary file to disk so that the rename cannot publish a file whose data is lost.
void syncFile(const std::string& tmp) {
  const int fd = ::open(tmp.c_str(), O_RDONLY);
  if (fd < 0) throwWriteError(tmp, "cannot reopen " + tmp + ": " + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int saved_errno = errno;
  ::close(fd);
  if (rc != 0) throwWriteError(tmp, "cannot sync " + tmp + ": " + std::strerror(saved_errno));
}

}  // namespace

CarmenLog readCarmenLog(const std::string& path, const ReadOptions& options) {
  checkReadOptions(options);
  LineReader reader(path, options.max_line_bytes);
  CarmenLog log;
  log.path = path;
  ParseScratch scratch;
  bool any_text = false;
  std::string_view line;
  while (reader.next(line)) {
    const LineContext ctx{path, reader.lineNumber(), options.max_rays};
    if (!any_text && !isBlank(line)) any_text = true;
    try {
      parseLine(ctx, line, log, scratch);
    } catch (const ParseError& e) {
      if (!options.skip_bad_lines) throw;
      ++log.skipped_lines;
      if (log.skipped_messages.size() < kMaxSkippedMessages) log.skipped_messages.emplace_back(e.what());
    }
  }
  if (!any_text) throw ParseError(path, 0, "empty file");
  if (log.scans.empty()) {
    throw ParseError(path, 0,
                     log.skipped_lines == 0
                         ? std::string("no FLASER line")
                         : "no valid FLASER line (" + std::to_string(log.skipped_lines) + " malformed lines skipped)");
  }
  finishScans(log, options);
  return log;
}

void writeCarmenLog(const std::string& path, const CarmenLog& log) {
  checkWritable(path, log);
  const std::string text = formatLog(log);
  const std::string tmp = path + ".tmp";
  if (endsWith(path, ".gz")) {
    writeGzipFile(tmp, text);
  } else {
    writePlainFile(tmp, text);
  }
  syncFile(tmp);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    throwWriteError(tmp, "cannot rename " + tmp + " to " + path + ": " + std::strerror(errno));
  }
}

}  // namespace selfloc::laser
