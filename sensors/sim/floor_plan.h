#pragma once
// A floor plan for the laser simulator: walls, doors that can be open or closed, and furniture, all as
// segments in the world frame (metres). Read from / written to a small text format (see floor_plan.cpp):
//   # comment
//   wall x1 y1 x2 y2
//   door NAME x1 y1 x2 y2          (the door leaf when closed; absent from the world when open)
//   box x y half_w half_h yaw_deg  (furniture: a rectangle's four sides)
//   waypoint x y                   (the route the simulated robot drives, in order)
#include <string>
#include <vector>

#include "engine/geometry/segment.h"

namespace selfloc::sim {

struct Door {
  std::string name;
  Segment leaf;
};

struct Box {
  Vec2 center = Vec2::Zero();
  double half_w = 0.0, half_h = 0.0, yaw = 0.0;  // metres, radians
};

struct FloorPlan {
  std::vector<Segment> walls;
  std::vector<Door> doors;
  std::vector<Box> boxes;
  std::vector<Vec2> waypoints;

  // Every obstacle segment of the world with the named doors closed (others open): walls, then the closed
  // doors' leaves, then the four sides of each box. A name that is not a door of the plan raises
  // InvalidArgument (a typo would otherwise silently leave a door open).
  std::vector<Segment> obstacles(const std::vector<std::string>& closed_doors) const;
};

// Parses the text format above; errors raise ParseError naming file and line. Besides the statement
// layouts above: `#` starts a comment anywhere on a line, blank lines are skipped, door names are unique,
// box half sizes are > 0, all numbers finite. readFloorPlan raises IoError for a file it cannot open.
FloorPlan readFloorPlan(const std::string& path);
FloorPlan parseFloorPlan(const std::string& text, const std::string& name = "<floor plan>");

// Addition: the four sides of a box, counter-clockwise from its (+half_w, -half_h) corner.
std::vector<Segment> boxSides(const Box& box);

// Addition: the text format of `plan` (doubles in shortest round-trip form, box yaw in degrees);
// parseFloorPlan(formatFloorPlan(p)) reproduces p up to the degree <-> radian conversion of box yaws.
std::string formatFloorPlan(const FloorPlan& plan);

}  // namespace selfloc::sim
