// Floor plans for the laser simulator: the text format of floor_plan.h, and the obstacle list a scan is
// cast against.
#include "sensors/sim/floor_plan.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string_view>
#include <unordered_set>

#include "engine/error.h"

namespace selfloc::sim {
namespace {

// Whitespace-separated fields of one line, with the comment (from '#') removed.
std::vector<std::string_view> splitFields(std::string_view line) {
  if (const auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
  std::vector<std::string_view> fields;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    const std::size_t start = i;
    while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i > start) fields.push_back(line.substr(start, i - start));
  }
  return fields;
}

// Reads the fields of one statement, raising ParseError at the statement's line.
class LineReader {
 public:
  LineReader(const std::string& file, std::size_t line, std::vector<std::string_view> fields)
      : file_(file), line_(line), fields_(std::move(fields)) {}

  std::string_view keyword() const { return fields_.front(); }

  // The statement must have exactly `n` fields after the keyword.
  void expectArity(std::size_t n, const char* layout) const {
    if (fields_.size() != n + 1) {
      fail(std::string(keyword()) + " takes " + std::to_string(n) + " fields (" + layout + "), got " +
           std::to_string(fields_.size() - 1));
    }
  }

  // Field i (1-based, after the keyword) as a finite double. from_chars rather than strtod: it is
  // locale-independent and rejects trailing garbage such as "1.5m".
  double number(std::size_t i) const {
    const std::string_view f = fields_[i];
    double v = 0.0;
    const char* first = f.data();
    if (!f.empty() && f.front() == '+') ++first;  // from_chars refuses a leading '+', people write it
    const auto [end, ec] = std::from_chars(first, f.data() + f.size(), v);
    if (ec != std::errc() || end != f.data() + f.size() || first == f.data() + f.size()) {
      fail("field " + std::to_string(i) + " of " + std::string(keyword()) + " is not a number: '" +
           std::string(f) + "'");
    }
    if (!std::isfinite(v)) {
      fail("field " + std::to_string(i) + " of " + std::string(keyword()) + " is not finite: '" +
           std::string(f) + "'");
    }
    return v;
  }

  std::string_view text(std::size_t i) const { return fields_[i]; }

  [[noreturn]] void fail(const std::string& message) const { throw ParseError(file_, line_, message); }

 private:
  const std::string& file_;
  std::size_t line_;
  std::vector<std::string_view> fields_;
};

Segment readSegment(const LineReader& r, std::size_t first) {
  return {Vec2(r.number(first), r.number(first + 1)), Vec2(r.number(first + 2), r.number(first + 3))};
}

// Shortest decimal text that reads back as the same double.
std::string shortest(double v) {
  std::array<char, 32> buf{};
  const auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  (void)ec;  // 32 characters always suffice for a double
  return std::string(buf.data(), end);
}

}  // namespace

std::vector<Segment> boxSides(const Box& box) {
  const Pose2 frame(box.center.x(), box.center.y(), box.yaw);
  const std::array<Vec2, 4> corners = {
      frame.apply({box.half_w, -box.half_h}), frame.apply({box.half_w, box.half_h}),
      frame.apply({-box.half_w, box.half_h}), frame.apply({-box.half_w, -box.half_h})};
  return {{corners[0], corners[1]}, {corners[1], corners[2]}, {corners[2], corners[3]},
          {corners[3], corners[0]}};
}

std::vector<Segment> FloorPlan::obstacles(const std::vector<std::string>& closed_doors) const {
  for (const auto& name : closed_doors) {
    const bool known = std::any_of(doors.begin(), doors.end(), [&](const Door& d) { return d.name == name; });
    if (!known) throw InvalidArgument("floor plan has no door named '" + name + "'");
  }
  std::vector<Segment> out = walls;
  out.reserve(walls.size() + doors.size() + 4 * boxes.size());
  for (const auto& door : doors) {
    if (std::find(closed_doors.begin(), closed_doors.end(), door.name) != closed_doors.end()) {
      out.push_back(door.leaf);
    }
  }
  for (const auto& box : boxes) {
    const auto sides = boxSides(box);
    out.insert(out.end(), sides.begin(), sides.end());
  }
  return out;
}

FloorPlan parseFloorPlan(const std::string& text, const std::string& name) {
  FloorPlan plan;
  std::unordered_set<std::string> door_names;
  std::istringstream in(text);
  std::string line;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    auto fields = splitFields(line);
    if (fields.empty()) continue;
    const LineReader r(name, line_no, std::move(fields));
    const std::string_view kw = r.keyword();
    if (kw == "wall") {
      r.expectArity(4, "x1 y1 x2 y2");
      plan.walls.push_back(readSegment(r, 1));
    } else if (kw == "door") {
      r.expectArity(5, "NAME x1 y1 x2 y2");
      std::string door_name(r.text(1));
      // A numeric "name" is almost always a forgotten name shifting the coordinates by one field.
      double ignored = 0.0;
      const auto [end, ec] = std::from_chars(door_name.data(), door_name.data() + door_name.size(), ignored);
      if (ec == std::errc() && end == door_name.data() + door_name.size()) {
        r.fail("door name must not be a number: '" + door_name + "'");
      }
      if (!door_names.insert(door_name).second) r.fail("duplicate door name '" + door_name + "'");
      plan.doors.push_back({std::move(door_name), readSegment(r, 2)});
    } else if (kw == "box") {
      r.expectArity(5, "x y half_w half_h yaw_deg");
      Box box;
      box.center = Vec2(r.number(1), r.number(2));
      box.half_w = r.number(3);
      box.half_h = r.number(4);
      box.yaw = degToRad(r.number(5));
      if (box.half_w <= 0.0 || box.half_h <= 0.0) r.fail("box half sizes must be positive");
      plan.boxes.push_back(box);
    } else if (kw == "waypoint") {
      r.expectArity(2, "x y");
      plan.waypoints.emplace_back(r.number(1), r.number(2));
    } else {
      r.fail("unknown keyword '" + std::string(kw) + "' (expected wall, door, box or waypoint)");
    }
  }
  return plan;
}

FloorPlan readFloorPlan(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open floor plan '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw IoError("cannot read floor plan '" + path + "'");
  return parseFloorPlan(text.str(), path);
}

std::string formatFloorPlan(const FloorPlan& plan) {
  std::ostringstream out;
  const auto seg = [&](const Segment& s) {
    out << shortest(s.a.x()) << ' ' << shortest(s.a.y()) << ' ' << shortest(s.b.x()) << ' '
        << shortest(s.b.y()) << '\n';
  };
  out << "# selfloc floor plan\n";
  for (const auto& w : plan.walls) {
    out << "wall ";
    seg(w);
  }
  for (const auto& d : plan.doors) {
    out << "door " << d.name << ' ';
    seg(d.leaf);
  }
  for (const auto& b : plan.boxes) {
    out << "box " << shortest(b.center.x()) << ' ' << shortest(b.center.y()) << ' ' << shortest(b.half_w)
        << ' ' << shortest(b.half_h) << ' ' << shortest(radToDeg(b.yaw)) << '\n';
  }
  for (const auto& p : plan.waypoints) out << "waypoint " << shortest(p.x()) << ' ' << shortest(p.y()) << '\n';
  return out.str();
}

}  // namespace selfloc::sim
