#pragma once
// A room plan for the omnidirectional renderer (sensors/sim/omni_render.h): vertical walls and blocks
// (pillars, wall pieces between door openings, lintels over doors) on a flat floor under a flat ceiling.
// Text format, one statement a line, `#` starts a comment, metres and grey levels 0-255:
//   ceiling HEIGHT GREY
//   floor GREY
//   wall X1 Y1 X2 Y2 GREY                 a thin wall from the floor to the ceiling
//   block X1 Y1 X2 Y2 GREY [Z_BOTTOM]     an axis-aligned block, corners (X1, Y1) < (X2, Y2), from
//                                         Z_BOTTOM (default 0) to the ceiling: a pillar, or a lintel
//   waypoint X Y                          the simulated drive's route, in order
// A door frame is the gap between two blocks of a thick wall with a lintel block over it.
#include <cstdint>
#include <string>
#include <vector>

#include "engine/pose2.h"

namespace selfloc::sim {

struct OmniWall {
  Vec2 a = Vec2::Zero(), b = Vec2::Zero();
  double grey = 160.0;
};

struct OmniBlock {
  Vec2 lo = Vec2::Zero(), hi = Vec2::Zero();  // axis-aligned corners, lo < hi
  double grey = 160.0;
  double z_bottom_m = 0.0;                    // > 0: hangs from the ceiling (a lintel)
};

// One vertical edge of the environment (a landmark of `omni localize`): where wall faces meet at a
// corner or end, from the floor up to top_m.
struct VerticalEdge {
  Vec2 xy = Vec2::Zero();
  double top_m = 0.0;
};

struct OmniPlan {
  double ceiling_m = 2.6;
  double ceiling_grey = 215.0;
  double floor_grey = 95.0;
  std::vector<OmniWall> walls;
  std::vector<OmniBlock> blocks;
  std::vector<Vec2> waypoints;

  // Every vertical edge: the ends of walls and the corners of floor-standing blocks, points closer than
  // 1 mm merged, a wall end continued by a collinear wall dropped. Its top is the ceiling, or a lintel's
  // bottom when the edge is a lintel's corner (a door frame).
  std::vector<VerticalEdge> verticalEdges() const;
};

// Parse errors raise ParseError naming file and line; readOmniPlan raises IoError for a file it cannot
// open.
OmniPlan parseOmniPlan(const std::string& text, const std::string& name = "<omni plan>");
OmniPlan readOmniPlan(const std::string& path);
std::string formatOmniPlan(const OmniPlan& plan);

// `count` poses drawn uniformly (position in the plan's bounding box, heading in (-pi, pi]) at least
// `clearance_m` from every wall and block; deterministic in `seed`. Throws InvalidArgument when the plan
// leaves no room.
std::vector<Pose2> randomFreePoses(const OmniPlan& plan, int count, std::uint64_t seed, double clearance_m = 0.4);

// The built-in plan: two rooms (5 x 4 m each) joined by a 0.1 m thick wall with two doors, a pillar in
// each room, and a route that leaves the first room through one door and returns through the other.
OmniPlan twoRoomOmniPlan();

}  // namespace selfloc::sim
