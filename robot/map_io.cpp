#include "robot/map_io.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>

#include "engine/error.h"
#include "robot/atomic_file.h"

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
