#include "sensors/floorcam/calibration_io.h"

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>

#include "engine/error.h"

namespace selfloc::floorcam {

namespace {

std::string readWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open " + path);
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw IoError("cannot read " + path);
  return s;
}

double number(const YAML::Node& node, const std::string& key, const std::string& name) {
  if (!node || node.IsNull()) throw ParseError(name, 0, "missing key '" + key + "'");
  if (!node.IsScalar()) throw ParseError(name, node.Mark().line + 1, "key '" + key + "' is not a number");
  double v = 0;
  try {
    v = node.as<double>();
  } catch (const YAML::Exception&) {
    throw ParseError(name, node.Mark().line + 1,
                     "key '" + key + "' is not a number (got '" + node.Scalar() + "')");
  }
  if (!std::isfinite(v)) throw ParseError(name, node.Mark().line + 1, "key '" + key + "' is not finite");
  return v;
}

int wholeNumber(const YAML::Node& node, const std::string& key, const std::string& name) {
  const double v = number(node, key, name);
  if (v != std::floor(v) || v < 1 || v > 1e6)
    throw ParseError(name, node.Mark().line + 1, "key '" + key + "' must be a positive whole number");
  return static_cast<int>(v);
}

std::string shortest(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace

vision::FloorCalibration parseCalibrationYaml(const std::string& text, const std::string& name) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ParseError(name, e.mark.line + 1, std::string("not valid YAML: ") + e.msg);
  }
  if (!root.IsMap()) throw ParseError(name, 0, "expected a YAML mapping with image_width, image_height, M, T");
  vision::FloorCalibration c;
  c.image_width = wholeNumber(root["image_width"], "image_width", name);
  c.image_height = wholeNumber(root["image_height"], "image_height", name);
  const YAML::Node m = root["M"];
  if (!m) throw ParseError(name, 0, "missing key 'M'");
  if (!m.IsSequence() || m.size() != 12)
    throw ParseError(name, m.Mark().line + 1, "key 'M' must be a list of 12 numbers (row-major 3 x 4)");
  for (int k = 0; k < 12; ++k) c.M(k / 4, k % 4) = number(m[k], "M[" + std::to_string(k) + "] (m" + std::to_string(k + 1) + ")", name);
  const YAML::Node t = root["T"];
  if (!t) throw ParseError(name, 0, "missing key 'T'");
  if (!t.IsMap()) throw ParseError(name, t.Mark().line + 1, "key 'T' must be a mapping {alpha_rad, dx_m, dy_m}");
  c.T.alpha_rad = number(t["alpha_rad"], "T.alpha_rad", name);
  c.T.dx_m = number(t["dx_m"], "T.dx_m", name);
  c.T.dy_m = number(t["dy_m"], "T.dy_m", name);
  if (c.M(2, 3) > 0.0 && c.M(2, 3) != 1.0) c.M /= c.M(2, 3);
  try {
    c.validate();
  } catch (const InvalidArgument& e) {
    throw ParseError(name, 0, e.what());
  }
  return c;
}

vision::FloorCalibration readCalibrationYaml(const std::string& path) {
  return parseCalibrationYaml(readWholeFile(path), path);
}

std::string formatCalibrationYaml(const vision::FloorCalibration& c, const std::vector<std::string>& comment) {
  c.validate();
  std::ostringstream o;
  for (const auto& line : comment) o << "# " << line << "\n";
  o << "image_width: " << c.image_width << "\n";
  o << "image_height: " << c.image_height << "\n";
  o << "M: [";
  for (int k = 0; k < 12; ++k) o << (k ? ", " : "") << shortest(c.M(k / 4, k % 4) == 0.0 ? 0.0 : c.M(k / 4, k % 4));
  o << "]   # row-major 3x4, eq. 4: frame S -> pixel\n";
  o << "T: {alpha_rad: " << shortest(c.T.alpha_rad) << ", dx_m: " << shortest(c.T.dx_m)
    << ", dy_m: " << shortest(c.T.dy_m) << "}   # eq. 5: frame S -> robot frame\n";
  return o.str();
}

std::vector<PoseLine> parsePosesText(const std::string& text, const std::string& name) {
  std::vector<PoseLine> out;
  std::set<std::string> seen;
  std::istringstream in(text);
  std::string line;
  std::size_t n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream ls(line);
    PoseLine p;
    std::string xs, ys, ts, extra;
    if (!(ls >> p.image_name >> xs >> ys >> ts) || (ls >> extra))
      throw ParseError(name, n, "expected 'image_name x y theta', got '" + line + "'");
    double v[3];
    const std::string* f[3] = {&xs, &ys, &ts};
    for (int k = 0; k < 3; ++k) {
      const auto r = std::from_chars(f[k]->data(), f[k]->data() + f[k]->size(), v[k]);
      if (r.ec != std::errc() || r.ptr != f[k]->data() + f[k]->size() || !std::isfinite(v[k]))
        throw ParseError(name, n, "'" + *f[k] + "' is not a finite number");
    }
    if (!seen.insert(p.image_name).second)
      throw ParseError(name, n, "image '" + p.image_name + "' has more than one line");
    p.pose = Pose2(v[0], v[1], v[2]);
    p.line = n;
    out.push_back(p);
  }
  return out;
}

std::vector<PoseLine> readPosesFile(const std::string& path) { return parsePosesText(readWholeFile(path), path); }

std::string formatPosesText(const std::vector<PoseLine>& poses, const std::string& header_comment) {
  std::ostringstream o;
  if (!header_comment.empty()) {
    std::istringstream h(header_comment);
    std::string l;
    while (std::getline(h, l)) o << "# " << l << "\n";
  }
  for (const auto& p : poses)
    o << p.image_name << " " << shortest(p.pose.x) << " " << shortest(p.pose.y) << " " << shortest(p.pose.theta) << "\n";
  return o.str();
}

}  // namespace selfloc::floorcam
