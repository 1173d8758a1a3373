#include "sensors/sim/omni_plan.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include <fmt/format.h>

#include "engine/error.h"
#include <numbers>

namespace selfloc::sim {
namespace {

constexpr double kMergeDistance_m = 1e-3;

struct Incidence {
  Vec2 xy;
  std::vector<Vec2> directions;  // unit vectors from the point along each face that ends there
  double top_m;
};

void addEnd(std::vector<Incidence>& points, const Vec2& p, const Vec2& along, double top) {
  for (auto& q : points) {
    if ((q.xy - p).norm() < kMergeDistance_m) {
      q.directions.push_back(along);
      q.top_m = std::min(q.top_m, top);
      return;
    }
  }
  points.push_back({p, {along}, top});
}

}  // namespace

std::vector<VerticalEdge> OmniPlan::verticalEdges() const {
  std::vector<Incidence> points;
  for (const auto& w : walls) {
    const Vec2 dir = (w.b - w.a).normalized();
    addEnd(points, w.a, dir, ceiling_m);
    addEnd(points, w.b, -dir, ceiling_m);
  }
  for (const auto& b : blocks) {
    if (b.z_bottom_m > 0.0) continue;
    const Vec2 c[4] = {{b.lo.x(), b.lo.y()}, {b.hi.x(), b.lo.y()}, {b.hi.x(), b.hi.y()}, {b.lo.x(), b.hi.y()}};
    for (int k = 0; k < 4; ++k) {
      addEnd(points, c[k], (c[(k + 1) % 4] - c[k]).normalized(), ceiling_m);
      addEnd(points, c[k], (c[(k + 3) % 4] - c[k]).normalized(), ceiling_m);
    }
  }
  std::vector<VerticalEdge> edges;
  for (const auto& p : points) {
    // Two faces continuing each other in a straight line make no edge.
    if (p.directions.size() == 2 && p.directions[0].dot(p.directions[1]) < -0.9998) continue;
    double top = p.top_m;
    for (const auto& b : blocks) {
      if (b.z_bottom_m <= 0.0) continue;
      const bool corner_x = std::abs(p.xy.x() - b.lo.x()) < kMergeDistance_m || std::abs(p.xy.x() - b.hi.x()) < kMergeDistance_m;
      const bool corner_y = std::abs(p.xy.y() - b.lo.y()) < kMergeDistance_m || std::abs(p.xy.y() - b.hi.y()) < kMergeDistance_m;
      if (corner_x && corner_y) top = std::min(top, b.z_bottom_m);
    }
    edges.push_back({p.xy, top});
  }
  return edges;
}

OmniPlan parseOmniPlan(const std::string& text, const std::string& name) {
  OmniPlan plan;
  plan.walls.clear();
  std::istringstream in(text);
  std::string line;
  std::size_t n = 0;
  bool any = false;
  while (std::getline(in, line)) {
    ++n;
    if (auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream ls(line);
    std::string word;
    if (!(ls >> word)) continue;
    std::vector<double> v;
    std::string tok;
    while (ls >> tok) {
      try {
        std::size_t used = 0;
        double x = std::stod(tok, &used);
        if (used != tok.size() || !std::isfinite(x)) throw std::invalid_argument(tok);
        v.push_back(x);
      } catch (const std::exception&) {
        throw ParseError(name, n, "'" + tok + "' is not a finite number");
      }
    }
    auto need = [&](std::size_t lo, std::size_t hi) {
      if (v.size() < lo || v.size() > hi)
        throw ParseError(name, n, "'" + word + "' takes " + std::to_string(lo) +
                                      (lo == hi ? "" : "-" + std::to_string(hi)) + " numbers");
    };
    auto grey = [&](double g) {
      if (g < 0.0 || g > 255.0) throw ParseError(name, n, "grey levels lie in [0, 255]");
      return g;
    };
    if (word == "ceiling") {
      need(2, 2);
      if (v[0] <= 0.0) throw ParseError(name, n, "the ceiling must be above the floor");
      plan.ceiling_m = v[0];
      plan.ceiling_grey = grey(v[1]);
    } else if (word == "floor") {
      need(1, 1);
      plan.floor_grey = grey(v[0]);
    } else if (word == "wall") {
      need(5, 5);
      OmniWall w{{v[0], v[1]}, {v[2], v[3]}, grey(v[4])};
      if ((w.b - w.a).norm() < 1e-3) throw ParseError(name, n, "a wall needs two distinct ends");
      plan.walls.push_back(w);
      any = true;
    } else if (word == "block") {
      need(5, 6);
      OmniBlock b{{v[0], v[1]}, {v[2], v[3]}, grey(v[4]), v.size() > 5 ? v[5] : 0.0};
      if (!(b.hi.x() - b.lo.x() >= 1e-3 && b.hi.y() - b.lo.y() >= 1e-3))
        throw ParseError(name, n, "a block's corners must satisfy X1 < X2 and Y1 < Y2");
      if (b.z_bottom_m < 0.0) throw ParseError(name, n, "a block's bottom must be >= 0");
      plan.blocks.push_back(b);
      any = true;
    } else if (word == "waypoint") {
      need(2, 2);
      plan.waypoints.push_back({v[0], v[1]});
    } else {
      throw ParseError(name, n, "unknown statement '" + word + "'");
    }
  }
  if (!any) throw ParseError(name, 0, "a plan needs at least one wall or block");
  for (const auto& b : plan.blocks)
    if (b.z_bottom_m >= plan.ceiling_m) throw ParseError(name, 0, "a block's bottom must lie below the ceiling");
  return plan;
}

OmniPlan readOmniPlan(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError("cannot open plan " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return parseOmniPlan(ss.str(), path);
}

std::string formatOmniPlan(const OmniPlan& p) {
  std::string out = "# selfloc omni plan (sensors/sim/omni_plan.h)\n";
  out += fmt::format("ceiling {} {}\nfloor {}\n", p.ceiling_m, p.ceiling_grey, p.floor_grey);
  for (const auto& w : p.walls)
    out += fmt::format("wall {} {} {} {} {}\n", w.a.x(), w.a.y(), w.b.x(), w.b.y(), w.grey);
  for (const auto& b : p.blocks) {
    out += fmt::format("block {} {} {} {} {}", b.lo.x(), b.lo.y(), b.hi.x(), b.hi.y(), b.grey);
    if (b.z_bottom_m > 0.0) out += fmt::format(" {}", b.z_bottom_m);
    out += "\n";
  }
  for (const auto& w : p.waypoints) out += fmt::format("waypoint {} {}\n", w.x(), w.y());
  return out;
}

std::vector<Pose2> randomFreePoses(const OmniPlan& plan, int count, std::uint64_t seed, double clearance_m) {
  Vec2 lo(1e300, 1e300), hi(-1e300, -1e300);
  auto grow = [&](const Vec2& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  };
  for (const auto& w : plan.walls) grow(w.a), grow(w.b);
  for (const auto& b : plan.blocks) grow(b.lo), grow(b.hi);
  auto segDist = [](const Vec2& p, const Vec2& a, const Vec2& b) {
    const Vec2 e = b - a;
    const double t = std::clamp((p - a).dot(e) / e.squaredNorm(), 0.0, 1.0);
    return (a + t * e - p).norm();
  };
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(lo.x(), hi.x()), uy(lo.y(), hi.y()), ut(-std::numbers::pi, std::numbers::pi);
  std::vector<Pose2> poses;
  for (long tries = 0; static_cast<int>(poses.size()) < count; ++tries) {
    if (tries > 100000L * (count + 1)) throw InvalidArgument("randomFreePoses: the plan leaves no free room");
    // y before x: GCC's order of the two arguments, which the language leaves unspecified (clang's
    // differed, so the same seed gave other poses).
    const double py = uy(rng), px = ux(rng);
    const Vec2 p(px, py);
    const double th = ut(rng);
    bool free = true;
    for (const auto& w : plan.walls) free = free && segDist(p, w.a, w.b) >= clearance_m;
    for (const auto& b : plan.blocks) {
      if (b.z_bottom_m > 0.0) continue;
      const Vec2 q = p.cwiseMax(b.lo).cwiseMin(b.hi);
      free = free && (q - p).norm() >= clearance_m;
    }
    if (free) poses.emplace_back(p.x(), p.y(), th);
  }
  return poses;
}

OmniPlan twoRoomOmniPlan() {
  const char* text = R"(# Two rooms of 5 x 4 m joined by a 0.1 m wall with two doors (0.9 m wide, 2.0 m high).
ceiling 2.6 215
floor 95
wall 0 0 10 0 150
wall 10 0 10 4 185
wall 10 4 0 4 165
wall 0 4 0 0 200
# the dividing wall: three pieces and the lintels over its doors
block 4.95 0 5.05 0.7 120
block 4.95 1.6 5.05 2.4 120
block 4.95 3.3 5.05 4 120
block 4.95 0.7 5.05 1.6 120 2.0
block 4.95 2.4 5.05 3.3 120 2.0
# a pillar in each room and a cupboard against a wall
block 2.2 2.3 2.6 2.7 60
block 7.6 1.4 8.0 1.8 235
block 0 3.3 0.8 4 110
waypoint 1.2 1.0
waypoint 3.6 1.1
waypoint 5.0 1.15
waypoint 6.4 1.0
waypoint 8.6 0.8
waypoint 9.0 2.4
waypoint 7.6 3.0
waypoint 5.0 2.85
waypoint 3.4 3.0
waypoint 1.6 3.0
waypoint 1.2 1.8
)";
  return parseOmniPlan(text, "<built-in two-room plan>");
}

}  // namespace selfloc::sim
