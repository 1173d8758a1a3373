#include "robot/io/map_io.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <system_error>
#include <vector>

#include "engine/error.h"
#include "engine/grid/cell_limit.h"
#include "robot/io/atomic_file.h"

namespace selfloc {

namespace {

namespace fs = std::filesystem;

// Locale-independent, shortest of 12 significant digits, always with a decimal point or exponent so a
// YAML reader sees a float ("2.0", not "2").
std::string number(double v) {
  std::array<char, 64> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::general, 12);
  std::string s(buf.data(), r.ptr);
  if (s == "-0") s = "0";
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return s;
}

// A YAML scalar: plain when it is made of safe characters only, otherwise double-quoted.
std::string yamlScalar(const std::string& s) {
  const bool plain = !s.empty() && s.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                                       "0123456789._/-+") == std::string::npos &&
                     s.front() != '-';
  if (plain) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}

// The cell rectangle a picture covers: the grid's bounds (one cell at the origin for an empty grid).
struct CellRect {
  CellIndex lo, hi;
  long width() const { return hi.x - lo.x + 1; }
  long height() const { return hi.y - lo.y + 1; }
};

CellRect gridRect(const VoteGrid& grid) {
  if (grid.empty()) return {};
  const CellIndex lo = grid.firstCell();
  return {lo, {lo.x + grid.width() - 1, lo.y + grid.height() - 1}};
}

// ---- PNG ------------------------------------------------------------------------------------------

void putBe32(std::string& out, std::uint32_t v) {
  out += static_cast<char>((v >> 24) & 0xff);
  out += static_cast<char>((v >> 16) & 0xff);
  out += static_cast<char>((v >> 8) & 0xff);
  out += static_cast<char>(v & 0xff);
}

void putChunk(std::string& out, const char type[4], const std::string& data) {
  putBe32(out, static_cast<std::uint32_t>(data.size()));
  out.append(type, 4);
  out += data;
  uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(type), 4);
  crc = crc32_z(crc, reinterpret_cast<const Bytef*>(data.data()), data.size());
  putBe32(out, static_cast<std::uint32_t>(crc));
}

// 8-bit RGB, no interlace; `rgb` is height rows of width * 3 bytes, top row first.
std::string encodePng(long width, long height, const std::vector<std::uint8_t>& rgb) {
  const std::size_t row = static_cast<std::size_t>(width) * 3;
  std::string raw;
  raw.reserve((row + 1) * static_cast<std::size_t>(height));
  for (long y = 0; y < height; ++y) {
    raw += '\0';  // filter type 0 (None)
    raw.append(reinterpret_cast<const char*>(rgb.data()) + static_cast<std::size_t>(y) * row, row);
  }
  uLongf packed_size = compressBound(static_cast<uLong>(raw.size()));
  std::string packed(packed_size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(packed.data()), &packed_size, reinterpret_cast<const Bytef*>(raw.data()),
                static_cast<uLong>(raw.size()), Z_DEFAULT_COMPRESSION) != Z_OK)
    throw IoError("cannot compress the PNG image data");
  packed.resize(packed_size);

  std::string png = "\x89PNG\r\n\x1a\n";
  std::string ihdr;
  putBe32(ihdr, static_cast<std::uint32_t>(width));
  putBe32(ihdr, static_cast<std::uint32_t>(height));
  ihdr += '\x08';  // bit depth
  ihdr += '\x02';  // colour type: RGB
  ihdr += '\0';    // compression: deflate
  ihdr += '\0';    // filter method 0
  ihdr += '\0';    // no interlace
  putChunk(png, "IHDR", ihdr);
  putChunk(png, "IDAT", packed);
  putChunk(png, "IEND", "");
  return png;
}

struct Rgb {
  std::uint8_t r, g, b;
};
constexpr Rgb kFreeColour{245, 245, 245};
constexpr Rgb kObstacleColour{35, 35, 35};
constexpr Rgb kUnknownColour{150, 150, 150};
constexpr Rgb kTrajectoryColour{30, 100, 230};
constexpr Rgb kStartColour{0, 170, 0};
constexpr Rgb kEndColour{220, 30, 30};

class Canvas {
 public:
  Canvas(long w, long h) : w_(w), h_(h), px_(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3) {}
  void set(long x, long y, Rgb c) {
    if (x < 0 || y < 0 || x >= w_ || y >= h_) return;
    const std::size_t i = (static_cast<std::size_t>(y) * static_cast<std::size_t>(w_) + static_cast<std::size_t>(x)) * 3;
    px_[i] = c.r;
    px_[i + 1] = c.g;
    px_[i + 2] = c.b;
  }
  void square(long x, long y, long radius, Rgb c) {
    for (long dy = -radius; dy <= radius; ++dy)
      for (long dx = -radius; dx <= radius; ++dx) set(x + dx, y + dy, c);
  }
  // Bresenham, with a square brush of the given radius.
  void line(long x0, long y0, long x1, long y1, long radius, Rgb c) {
    const long dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0);
    const long sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
    long err = dx + dy;
    for (;;) {
      square(x0, y0, radius, c);
      if (x0 == x1 && y0 == y1) break;
      const long e2 = 2 * err;
      if (e2 >= dy) {
        err += dy;
        x0 += sx;
      }
      if (e2 <= dx) {
        err += dx;
        y0 += sy;
      }
    }
  }
  const std::vector<std::uint8_t>& pixels() const { return px_; }

 private:
  long w_, h_;
  std::vector<std::uint8_t> px_;
};

}  // namespace

void writeMapServer(const VoteGrid& grid, const std::string& yaml_path, const std::string& pgm_path) {
  const CellRect rect = gridRect(grid);
  const long w = rect.width(), h = rect.height();
  std::string pgm = "P5\n" + std::to_string(w) + " " + std::to_string(h) + "\n255\n";
  const std::size_t header = pgm.size();
  pgm.resize(header + static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  std::size_t i = header;
  for (long cy = rect.hi.y; cy >= rect.lo.y; --cy)  // row 0 is the top: the largest y
    for (long cx = rect.lo.x; cx <= rect.hi.x; ++cx) {
      const CellState s = grid.state(cx, cy);
      pgm[i++] = static_cast<char>(s == CellState::Free ? 254 : s == CellState::Obstacle ? 0 : 205);
    }

  const fs::path yaml(yaml_path), image(pgm_path);
  std::string image_field = pgm_path;
  fs::path pgm_file = image;
  if (image.is_relative()) {
    pgm_file = yaml.parent_path() / image;  // where map_server will look for it
  } else {
    std::error_code ec;
    const fs::path yaml_dir = fs::absolute(yaml, ec).parent_path().lexically_normal();
    if (!ec && image.parent_path().lexically_normal() == yaml_dir) image_field = image.filename().string();
  }
  writeFileAtomically(pgm_file.string(), pgm);

  const Vec2 o = grid.cellCorner(rect.lo);
  std::string y;
  y += "image: " + yamlScalar(image_field) + "\n";
  y += "mode: trinary\n";
  y += "resolution: " + number(grid.resolution()) + "\n";
  y += "origin: [" + number(o.x()) + ", " + number(o.y()) + ", 0.0]\n";
  y += "negate: 0\n";
  y += "occupied_thresh: 0.65\n";
  y += "free_thresh: 0.196\n";
  writeFileAtomically(yaml_path, y);
}

void writeMapPng(const VoteGrid& grid, const std::vector<Pose2>& trajectory, const std::string& path, int scale) {
  if (scale < 1 || scale > 64) throw InvalidArgument("map picture: scale must lie in [1, 64], got " + std::to_string(scale));
  for (const Pose2& p : trajectory)
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) throw InvalidArgument("map picture: non-finite trajectory pose");

  CellRect rect = gridRect(grid);
  bool have = !grid.empty();
  for (const Pose2& p : trajectory) {
    const CellIndex c = grid.worldToCell(p.translation());
    if (!have) {
      rect = {c, c};
      have = true;
    }
    rect.lo = {std::min(rect.lo.x, c.x), std::min(rect.lo.y, c.y)};
    rect.hi = {std::max(rect.hi.x, c.x), std::max(rect.hi.y, c.y)};
  }
  const double pixels = static_cast<double>(rect.width()) * static_cast<double>(rect.height()) * scale * scale;
  if (pixels > static_cast<double>(std::size_t{1} << 28))
    throw InvalidArgument("map picture: " + std::to_string(rect.width() * scale) + " x " +
                          std::to_string(rect.height() * scale) + " pixels is too large");
  const long W = rect.width() * scale, H = rect.height() * scale;

  Canvas canvas(W, H);
  for (long py = 0; py < H; ++py) {
    const long cy = rect.hi.y - py / scale;
    for (long px = 0; px < W; ++px) {
      const CellState s = grid.state(rect.lo.x + px / scale, cy);
      canvas.set(px, py, s == CellState::Free ? kFreeColour : s == CellState::Obstacle ? kObstacleColour : kUnknownColour);
    }
  }

  // World -> pixel: x grows right from the left edge of cell rect.lo.x, y grows down from the top edge
  // of cell rect.hi.y.
  const double res = grid.resolution();
  auto toPixel = [&](const Pose2& p) {
    const double u = (p.x / res - static_cast<double>(rect.lo.x)) * scale;
    const double v = (static_cast<double>(rect.hi.y) + 1.0 - p.y / res) * scale;
    return std::array<long, 2>{std::clamp(static_cast<long>(std::floor(u)), 0L, W - 1),
                               std::clamp(static_cast<long>(std::floor(v)), 0L, H - 1)};
  };
  const long brush = scale / 4;
  for (std::size_t k = 1; k < trajectory.size(); ++k) {
    const auto a = toPixel(trajectory[k - 1]), b = toPixel(trajectory[k]);
    canvas.line(a[0], a[1], b[0], b[1], brush, kTrajectoryColour);
  }
  if (!trajectory.empty()) {
    const long marker = std::max(2L, static_cast<long>(scale));
    const auto s = toPixel(trajectory.front()), e = toPixel(trajectory.back());
    canvas.square(s[0], s[1], marker, kStartColour);
    canvas.square(e[0], e[1], marker, kEndColour);
  }
  writeFileAtomically(path, encodePng(W, H, canvas.pixels()));
}

}  // namespace selfloc


// ---- Reading map_server maps ------------------------------------------------------------------------

namespace selfloc {

namespace {

namespace fs = std::filesystem;

// The range of a map_server map's resolution and of its coordinates (origin and far corner).
constexpr double kMinResolution_m = 1e-6, kMaxResolution_m = 1e6, kMaxCoordinate_m = 1e8;

// The YAML of a map_server map is a flat mapping of scalars and one sequence (origin). This reads
// exactly that subset of YAML: "key: value" lines whose values are plain, single- or double-quoted, or
// flow sequences "[a, b, c]"; block sequences ("key:" then indented "- a" lines); '#' comments; "---"
// and "..." document markers. Anything else is a ParseError naming the line, never a guess.
struct YamlValue {
  std::string scalar;
  std::vector<std::string> items;
  bool is_sequence = false;
  std::size_t line = 0;
};

struct MapYaml {
  std::string file;
  std::map<std::string, YamlValue> values;

  const YamlValue* find(const std::string& key) const {
    const auto it = values.find(key);
    return it == values.end() ? nullptr : &it->second;
  }
  const YamlValue& require(const std::string& key) const {
    const YamlValue* v = find(key);
    if (!v) throw ParseError(file, 0, "missing key '" + key + "'");
    return *v;
  }
  std::string scalar(const std::string& key) const {
    const YamlValue& v = require(key);
    if (v.is_sequence)
      throw ParseError(file, v.line, key + (v.items.empty() ? ": empty value" : ": expected a single value, got a sequence"));
    return v.scalar;
  }
  [[noreturn]] void fail(const std::string& key, const std::string& message) const {
    throw ParseError(file, require(key).line, key + ": " + message);
  }
};

// A map YAML is a few hundred bytes; anything over this is not one (and is not read into memory).
constexpr std::size_t kMaxYamlBytes = std::size_t{1} << 20;

bool isBlank(char c) { return c == ' ' || c == '\t'; }

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && isBlank(s[b])) ++b;
  while (e > b && isBlank(s[e - 1])) --e;
  return s.substr(b, e - b);
}

// Checks what could keep a file from being read, as a ParseError for the whole file (line 0).
void checkReadable(const std::string& path, const std::string& what) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw ParseError(path, 0, "cannot open the " + what + ": no such file");
  if (fs::is_directory(st)) throw ParseError(path, 0, "cannot read the " + what + ": it is a directory");
}

std::string readYamlText(const std::string& path) {
  checkReadable(path, "map YAML");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParseError(path, 0, "cannot open the map YAML");
  std::string data(kMaxYamlBytes + 1, '\0');
  in.read(data.data(), static_cast<std::streamsize>(data.size()));
  if (in.bad()) throw ParseError(path, 0, "cannot read the map YAML");
  data.resize(static_cast<std::size_t>(in.gcount()));
  if (data.size() > kMaxYamlBytes)
    throw ParseError(path, 0, "larger than " + std::to_string(kMaxYamlBytes) + " bytes: not a map_server YAML");
  return data;
}

// The value text after "key:" or "-", without its comment; a quoted scalar is unquoted. Returns an
// error message, empty on success.
std::string parseScalar(const std::string& raw, std::string& out) {
  const std::string s = trim(raw);
  out.clear();
  if (s.empty() || (s[0] != '"' && s[0] != '\'')) {
    std::size_t cut = s.size();  // a comment starts at a '#' that opens the value or follows a blank
    for (std::size_t i = 0; i < s.size(); ++i)
      if (s[i] == '#' && (i == 0 || isBlank(s[i - 1]))) {
        cut = i;
        break;
      }
    out = trim(s.substr(0, cut));
    return {};
  }
  const char q = s[0];
  std::size_t i = 1;
  for (; i < s.size(); ++i) {
    if (q == '"' && s[i] == '\\' && i + 1 < s.size()) {
      out += s[++i];  // \" and \\, what writeMapServer writes
    } else if (s[i] == q) {
      if (q == '\'' && i + 1 < s.size() && s[i + 1] == '\'') {
        out += '\'';  // '' is a quote inside a single-quoted scalar
        ++i;
      } else {
        break;
      }
    } else {
      out += s[i];
    }
  }
  if (i >= s.size()) return "unterminated quoted string";
  const std::string rest = trim(s.substr(i + 1));
  if (!rest.empty() && rest[0] != '#') return "unexpected text after the quoted string: '" + rest + "'";
  return {};
}

MapYaml parseMapYaml(const std::string& file, std::string text) {
  MapYaml y;
  y.file = file;
  if (text.empty()) throw ParseError(file, 0, "empty file: not a map_server YAML");
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);  // a UTF-8 byte order mark
  std::string block_key;  // the last "key:" with nothing after it: "- item" lines may follow
  std::size_t line_no = 0, pos = 0;
  while (pos < text.size()) {
    const std::size_t eol = std::min(text.find('\n', pos), text.size());
    std::string line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    for (const char c : line)
      if (static_cast<unsigned char>(c) < 0x20 && c != '\t')
        throw ParseError(file, line_no, "binary data: not a map_server YAML");
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    if (t == "---" || t == "...") {
      block_key.clear();
      continue;
    }
    if (isBlank(line[0])) {
      if (block_key.empty() || t[0] != '-' || (t.size() > 1 && !isBlank(t[1])))
        throw ParseError(file, line_no, "unexpected indented line (only \"- item\" lines under an empty \"key:\" are read)");
      std::string item;
      if (const std::string e = parseScalar(t.substr(1), item); !e.empty()) throw ParseError(file, line_no, block_key + ": " + e);
      if (item.empty()) throw ParseError(file, line_no, block_key + ": empty item in the sequence");
      y.values[block_key].items.push_back(item);
      continue;
    }
    block_key.clear();
    const std::size_t colon = line.find(':');
    const std::string key = colon == std::string::npos ? std::string() : trim(line.substr(0, colon));
    if (key.empty() || (colon + 1 < line.size() && !isBlank(line[colon + 1])) ||
        key.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_") != std::string::npos)
      throw ParseError(file, line_no, "expected 'key: value', got '" + t + "'");
    if (const YamlValue* dup = y.find(key))
      throw ParseError(file, line_no, "duplicate key '" + key + "' (first on line " + std::to_string(dup->line) + ")");
    YamlValue v;
    v.line = line_no;
    const std::string raw = trim(line.substr(colon + 1));
    if (!raw.empty() && raw[0] == '[') {
      const std::size_t close = raw.find(']');
      if (close == std::string::npos) throw ParseError(file, line_no, key + ": unterminated '[' sequence");
      const std::string rest = trim(raw.substr(close + 1));
      if (!rest.empty() && rest[0] != '#') throw ParseError(file, line_no, key + ": unexpected text after ']'");
      v.is_sequence = true;
      const std::string inner = raw.substr(1, close - 1);
      for (std::size_t from = 0; !trim(inner).empty();) {
        const std::size_t comma = std::min(inner.find(',', from), inner.size());
        std::string item;
        if (const std::string e = parseScalar(inner.substr(from, comma - from), item); !e.empty())
          throw ParseError(file, line_no, key + ": " + e);
        if (item.empty()) throw ParseError(file, line_no, key + ": empty item in the sequence");
        v.items.push_back(item);
        if (comma == inner.size()) break;
        from = comma + 1;
      }
    } else if (!raw.empty() && raw[0] == '{') {
      throw ParseError(file, line_no, key + ": a nested mapping is not a map_server value");
    } else {
      if (const std::string e = parseScalar(raw, v.scalar); !e.empty()) throw ParseError(file, line_no, key + ": " + e);
      if (v.scalar.empty() && (raw.empty() || raw[0] == '#')) {
        v.is_sequence = true;  // "key:" alone opens a block sequence (or is an empty value)
        block_key = key;
      }
    }
    y.values.emplace(key, std::move(v));
  }
  return y;
}

// A YAML number: decimal or exponent notation with an optional sign; finite.
bool parseNumber(const std::string& s, double& out) {
  const char* b = s.data();
  const char* e = s.data() + s.size();
  if (b != e && *b == '+') ++b;
  if (b == e) return false;
  const auto r = std::from_chars(b, e, out);
  return r.ec == std::errc() && r.ptr == e && std::isfinite(out);
}

double yamlNumber(const MapYaml& y, const std::string& key) {
  const std::string s = y.scalar(key);
  double v = 0.0;
  if (!parseNumber(s, v)) y.fail(key, "'" + s + "' is not a number");
  return v;
}

double yamlFraction(const MapYaml& y, const std::string& key) {
  const double v = yamlNumber(y, key);
  if (v < 0.0 || v > 1.0) y.fail(key, number(v) + " is outside [0, 1]");
  return v;
}

// ---- PGM ------------------------------------------------------------------------------------------

// Netpbm PGM, read from a stream without loading more than the header and the raster it announces.
class PgmReader {
 public:
  explicit PgmReader(const std::string& file) : file_(file), in_(file, std::ios::binary) {
    if (!in_) throw ParseError(file_, 0, "cannot open the map image");
  }

  // Magic, width, height, maxval. Leaves the stream at the first sample.
  void readHeader() {
    const int p = get(), k = get();
    if (p == EOF) throw ParseError(file_, 0, "empty file: not a PGM image");
    if (p != 'P' || (k != '2' && k != '5')) {
      if (p == 'P' && k >= '1' && k <= '7')
        fail("a Netpbm 'P" + std::string(1, static_cast<char>(k)) + "' image, not a PGM (only P2 and P5 are read)");
      fail("not a PGM image (it does not start with P2 or P5)");
    }
    binary_ = k == '5';
    if (!isWhite(peek()) && peek() != '#') fail("not a PGM image (no whitespace after the magic number)");
    width_ = headerNumber("width");
    height_ = headerNumber("height");
    maxval_ = headerNumber("maxval");
    if (width_ == 0 || height_ == 0)
      fail("width and height must be positive, got " + std::to_string(width_) + " x " + std::to_string(height_));
    if (static_cast<double>(width_) * static_cast<double>(height_) > static_cast<double>(VoteGrid::kMaxCells))
      fail(std::to_string(width_) + " x " + std::to_string(height_) + " pixels is more than 2^28 cells");
    if (static_cast<double>(width_) * static_cast<double>(height_) > static_cast<double>(maxCells()))
      fail(std::to_string(width_) + " x " + std::to_string(height_) + " pixels is more than max_cells = " +
           std::to_string(maxCells()));
    if (maxval_ < 1 || maxval_ > 65535) fail("maxval " + std::to_string(maxval_) + " is outside 1 .. 65535");
    // One whitespace character ends the header of a binary PGM; the raster follows.
    if (binary_ && !isWhite(get())) fail("no whitespace after maxval");
    // Refuse a raster the file cannot hold before anyone allocates room for it: a binary sample takes
    // bytesPerSample() bytes, a plain one at least a digit and a separator.
    std::error_code ec;
    const std::uintmax_t size = fs::file_size(file_, ec);
    const std::streamoff here = in_.tellg();
    const std::uint64_t n = width_ * height_;
    if (!ec && here >= 0 && size >= static_cast<std::uintmax_t>(here)) {
      const std::uintmax_t left = size - static_cast<std::uintmax_t>(here);
      if (binary_ && left < n * bytesPerSample())
        truncated(std::to_string(left) + " of " + std::to_string(n * bytesPerSample()) + " bytes");
      if (!binary_ && left + 1 < 2 * n) truncated("the file is too short for " + std::to_string(n) + " samples");
    }
  }

  long width() const { return static_cast<long>(width_); }
  long height() const { return static_cast<long>(height_); }
  unsigned maxval() const { return static_cast<unsigned>(maxval_); }
  std::uint64_t bytesPerSample() const { return maxval_ > 255 ? 2 : 1; }

  // Calls f(sample) for every sample in file order (row 0 first, the top row of the map).
  template <class F>
  void readSamples(F&& f) {
    const std::uint64_t n = width_ * height_;
    if (binary_) {
      const std::size_t row_bytes = static_cast<std::size_t>(width_ * bytesPerSample());
      std::vector<unsigned char> row(row_bytes);
      for (std::uint64_t r = 0; r < height_; ++r) {
        in_.read(reinterpret_cast<char*>(row.data()), static_cast<std::streamsize>(row_bytes));
        if (static_cast<std::size_t>(in_.gcount()) != row_bytes)
          truncated(std::to_string(r * row_bytes + static_cast<std::uint64_t>(in_.gcount())) + " of " +
                    std::to_string(n * bytesPerSample()) + " bytes");
        for (std::uint64_t c = 0; c < width_; ++c) {
          const unsigned v = bytesPerSample() == 1 ? row[c] : (unsigned{row[2 * c]} << 8) | row[2 * c + 1];  // big-endian
          check(v, r * width_ + c);
          f(v);
        }
      }
    } else {
      for (std::uint64_t i = 0; i < n; ++i) {
        skipWhiteAndComments();
        if (peek() == EOF) truncated(std::to_string(i) + " of " + std::to_string(n) + " samples");
        if (!isDigit(peek()))
          fail("pixel " + std::to_string(i) + ": expected a decimal sample, got '" + printable(peek()) + "'", line_);
        const std::uint64_t v = digits("sample");
        check(v, i);
        f(static_cast<unsigned>(v));
      }
    }
  }

 private:
  int get() {
    const int c = in_.get();
    if (c == '\n') ++line_;
    return c == std::char_traits<char>::eof() ? EOF : c;
  }
  int peek() {
    const int c = in_.peek();
    return c == std::char_traits<char>::eof() ? EOF : c;
  }
  static bool isWhite(int c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }
  static bool isDigit(int c) { return c >= '0' && c <= '9'; }
  static std::string printable(int c) {
    if (c >= 0x20 && c < 0x7f) return std::string(1, static_cast<char>(c));
    std::array<char, 8> buf{};
    std::snprintf(buf.data(), buf.size(), "\\x%02x", static_cast<unsigned>(c) & 0xffu);
    return buf.data();
  }
  void skipWhiteAndComments() {
    for (;;) {
      const int c = peek();
      if (isWhite(c)) {
        get();
      } else if (c == '#') {
        while (peek() != EOF && peek() != '\n') get();
      } else {
        return;
      }
    }
  }
  // Decimal digits; stops at the first non-digit. Values past 2^40 are absurd for every field.
  std::uint64_t digits(const std::string& what) {
    std::uint64_t v = 0;
    while (isDigit(peek())) {
      v = v * 10 + static_cast<std::uint64_t>(get() - '0');
      if (v > (std::uint64_t{1} << 40)) fail(what + " is absurdly large");
    }
    return v;
  }
  std::uint64_t headerNumber(const std::string& what) {
    skipWhiteAndComments();
    if (peek() == EOF) fail("truncated header: no " + what);
    if (!isDigit(peek())) fail("expected the " + what + " (a decimal number), got '" + printable(peek()) + "'");
    const std::uint64_t v = digits(what);
    if (!isWhite(peek()) && peek() != '#' && peek() != EOF)
      fail("expected whitespace after the " + what + ", got '" + printable(peek()) + "'");
    return v;
  }
  void check(std::uint64_t v, std::uint64_t i) {
    if (v > maxval_)
      fail("sample " + std::to_string(v) + " at row " + std::to_string(i / width_) + ", column " +
               std::to_string(i % width_) + " is above maxval " + std::to_string(maxval_),
           binary_ ? 0 : line_);
  }
  [[noreturn]] void truncated(const std::string& detail) { fail("truncated pixel data: " + detail, 0); }
  [[noreturn]] void fail(const std::string& message) { fail(message, line_); }
  [[noreturn]] void fail(const std::string& message, std::size_t line) { throw ParseError(file_, line, message); }

  std::string file_;
  std::ifstream in_;
  std::size_t line_ = 1;  // of the header (and of a plain PGM's samples)
  bool binary_ = false;
  std::uint64_t width_ = 0, height_ = 0, maxval_ = 0;
};

}  // namespace

OccupancyGrid readMapServer(const std::string& yaml_path) {
  const MapYaml y = parseMapYaml(yaml_path, readYamlText(yaml_path));

  const std::string image = y.scalar("image");
  if (image.empty()) y.fail("image", "empty image file name");
  OccupancyGrid grid;
  grid.resolution = yamlNumber(y, "resolution");
  if (grid.resolution <= 0.0) y.fail("resolution", number(grid.resolution) + " is not a positive number of metres");
  // Beyond these the cell coordinates lose their precision or the grid its meaning (a 1e12 m cell, a
  // map 1e300 m away): an error here rather than a hang or an empty map further on.
  if (!(grid.resolution >= kMinResolution_m && grid.resolution <= kMaxResolution_m))
    y.fail("resolution", number(grid.resolution) + " m is out of range [" + number(kMinResolution_m) + ", " +
                             number(kMaxResolution_m) + "] m");
  const YamlValue& origin = y.require("origin");
  if (!origin.is_sequence || origin.items.size() != 3) y.fail("origin", "expected [x, y, yaw]");
  double o[3];
  for (int i = 0; i < 3; ++i)
    if (!parseNumber(origin.items[static_cast<std::size_t>(i)], o[i]))
      y.fail("origin", "'" + origin.items[static_cast<std::size_t>(i)] + "' is not a number");
  // A yaw rotates the whole grid about its origin; OccupancyGrid cells are axis-aligned.
  if (std::abs(o[2]) > 1e-9)
    y.fail("origin", "yaw " + number(o[2]) + " is not supported: only maps aligned with the world axes (yaw 0) are read");
  if (!(std::abs(o[0]) <= kMaxCoordinate_m && std::abs(o[1]) <= kMaxCoordinate_m))
    y.fail("origin", "[" + number(o[0]) + ", " + number(o[1]) + "] is out of range (|x|, |y| <= " +
                         number(kMaxCoordinate_m) + " m)");
  grid.origin = {o[0], o[1]};

  const std::string negate_text = y.scalar("negate");
  bool negate = false;
  if (negate_text == "1" || negate_text == "true" || negate_text == "True" || negate_text == "TRUE")
    negate = true;
  else if (!(negate_text == "0" || negate_text == "false" || negate_text == "False" || negate_text == "FALSE"))
    y.fail("negate", "'" + negate_text + "' is not 0, 1, true or false");
  const double occupied_thresh = yamlFraction(y, "occupied_thresh");
  const double free_thresh = yamlFraction(y, "free_thresh");
  if (y.find("mode")) {
    const std::string mode = y.scalar("mode");
    if (mode == "raw") y.fail("mode", "raw is not supported (its pixels are occupancy values, not shades)");
    if (mode != "trinary" && mode != "scale") y.fail("mode", "'" + mode + "' is not trinary, scale or raw");
  }

  fs::path image_path(image);
  if (image_path.is_relative()) image_path = fs::path(yaml_path).parent_path() / image_path;
  const std::string pgm = image_path.string();
  {
    std::error_code ec;
    const fs::file_status st = fs::status(image_path, ec);
    if (ec || !fs::exists(st)) y.fail("image", "'" + image + "': no such file (looked for " + pgm + ")");
    if (fs::is_directory(st)) y.fail("image", "'" + image + "' is a directory (" + pgm + ")");
  }
  PgmReader r(pgm);
  r.readHeader();

  // Each possible sample's state, as map_server classifies it.
  std::vector<CellState> state_of(r.maxval() + 1);
  for (unsigned v = 0; v <= r.maxval(); ++v) {
    // Computed as map_server does, so that a shade exactly at a threshold falls the same way.
    const double p = static_cast<double>(negate ? v : r.maxval() - v) / r.maxval();
    state_of[v] = p > occupied_thresh ? CellState::Obstacle : p < free_thresh ? CellState::Free : CellState::Unknown;
  }
  const double far_x = o[0] + static_cast<double>(r.width()) * grid.resolution;
  const double far_y = o[1] + static_cast<double>(r.height()) * grid.resolution;
  if (!(std::abs(far_x) <= kMaxCoordinate_m && std::abs(far_y) <= kMaxCoordinate_m))
    y.fail("resolution", number(grid.resolution) + " m with the origin and the image's " + std::to_string(r.width()) +
                             " x " + std::to_string(r.height()) + " pixels puts the map's far corner at [" +
                             number(far_x) + ", " + number(far_y) + "], out of range (|x|, |y| <= " +
                             number(kMaxCoordinate_m) + " m)");
  grid.width = r.width();
  grid.height = r.height();
  grid.cells.resize(static_cast<std::size_t>(grid.width) * static_cast<std::size_t>(grid.height));
  std::size_t i = 0;
  r.readSamples([&](unsigned v) {
    // File order is top row first; the grid's row 0 is the bottom.
    const std::size_t row = static_cast<std::size_t>(grid.height) - 1 - i / static_cast<std::size_t>(grid.width);
    const std::size_t col = i % static_cast<std::size_t>(grid.width);
    grid.cells[row * static_cast<std::size_t>(grid.width) + col] = state_of[v];
    ++i;
  });
  return grid;
}

}  // namespace selfloc
