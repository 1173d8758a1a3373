#include "robot/io/svg.h"

#include <cmath>
#include <cstdio>


namespace selfloc {

namespace {
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", v);
  return buf;
}
std::string xmlEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else o += c;
  }
  return o;
}
}  // namespace

void SvgPicture::include(const Vec2& p) {
  if (!std::isfinite(p.x()) || !std::isfinite(p.y())) return;
  xmin_ = std::min(xmin_, p.x()), xmax_ = std::max(xmax_, p.x());
  ymin_ = std::min(ymin_, p.y()), ymax_ = std::max(ymax_, p.y());
}

void SvgPicture::points(const std::vector<Vec2>& pts, const std::string& colour, double r) {
  for (const Vec2& p : pts) {
    include(p);
    body_ += "<circle cx=\"" + num(p.x()) + "\" cy=\"" + num(-p.y()) + "\" r=\"" + num(r) +
             "\" fill=\"" + colour + "\"/>\n";
  }
}

void SvgPicture::segments(const std::vector<Segment>& segs, const std::string& colour, double w) {
  for (const Segment& s : segs) {
    include(s.a), include(s.b);
    body_ += "<line x1=\"" + num(s.a.x()) + "\" y1=\"" + num(-s.a.y()) + "\" x2=\"" + num(s.b.x()) +
             "\" y2=\"" + num(-s.b.y()) + "\" stroke=\"" + colour + "\" stroke-width=\"" + num(w) +
             "\" stroke-linecap=\"round\"/>\n";
  }
}

void SvgPicture::pose(const Pose2& p, const std::string& colour, double size) {
  const Vec2 tip = p.apply({size, 0}), l = p.apply({-0.4 * size, 0.4 * size}),
             r = p.apply({-0.4 * size, -0.4 * size});
  include(tip), include(l), include(r);
  body_ += "<polygon points=\"" + num(tip.x()) + "," + num(-tip.y()) + " " + num(l.x()) + "," +
           num(-l.y()) + " " + num(r.x()) + "," + num(-r.y()) + "\" fill=\"" + colour +
           "\" fill-opacity=\"0.7\"/>\n";
}

void SvgPicture::text(const Vec2& at, const std::string& s, const std::string& colour) {
  include(at);
  body_ += "<text x=\"" + num(at.x()) + "\" y=\"" + num(-at.y()) + "\" font-size=\"0.25\" fill=\"" +
           colour + "\" font-family=\"sans-serif\">" + xmlEscape(s) + "</text>\n";
}

std::string SvgPicture::str(double ppm) const {
  double x0 = xmin_, x1 = xmax_, y0 = ymin_, y1 = ymax_;
  if (x0 > x1) x0 = y0 = -1, x1 = y1 = 1;
  x0 -= 0.5, y0 -= 0.5, x1 += 0.5, y1 += 0.5;
  const double w = x1 - x0, h = y1 - y0;
  std::string grid;
  for (double gx = std::ceil(x0); gx <= x1; gx += 1)
    grid += "<line x1=\"" + num(gx) + "\" y1=\"" + num(-y1) + "\" x2=\"" + num(gx) + "\" y2=\"" +
            num(-y0) + "\"/>\n";
  for (double gy = std::ceil(y0); gy <= y1; gy += 1)
    grid += "<line x1=\"" + num(x0) + "\" y1=\"" + num(-gy) + "\" x2=\"" + num(x1) + "\" y2=\"" +
            num(-gy) + "\"/>\n";
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + num(w * ppm) + "\" height=\"" +
         num(h * ppm) + "\" viewBox=\"" + num(x0) + " " + num(-y1) + " " + num(w) + " " + num(h) +
         "\">\n<rect x=\"" + num(x0) + "\" y=\"" + num(-y1) + "\" width=\"" + num(w) + "\" height=\"" +
         num(h) + "\" fill=\"white\"/>\n<g stroke=\"#e4e4e4\" stroke-width=\"0.01\">\n" + grid +
         "</g>\n" + body_ + "</svg>\n";
}

}  // namespace selfloc
