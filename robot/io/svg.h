#pragma once
// SVG pictures of partial maps: scan points, segments, poses. World metres, y up (the SVG is flipped
// so the picture reads like a map), with a 1 m grid for scale.
#include <string>
#include <vector>

#include "engine/geometry/segment.h"

namespace selfloc {

class SvgPicture {
 public:
  void points(const std::vector<Vec2>& p, const std::string& colour, double radius_m = 0.02);
  void segments(const std::vector<Segment>& s, const std::string& colour, double width_m = 0.03);
  void pose(const Pose2& p, const std::string& colour, double size_m = 0.3);
  void text(const Vec2& at, const std::string& s, const std::string& colour = "#333");
  // The document, sized to the content plus a margin, `pixels_per_metre` wide per metre.
  std::string str(double pixels_per_metre = 60.0) const;

 private:
  void include(const Vec2& p);
  std::string body_;
  double xmin_ = 1e300, ymin_ = 1e300, xmax_ = -1e300, ymax_ = -1e300;
};

}  // namespace selfloc
