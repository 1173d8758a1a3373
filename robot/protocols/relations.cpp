#include "robot/protocols/relations.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <numeric>
#include <unordered_set>

#include "engine/error.h"
#include "robot/io/line_reader.h"

namespace selfloc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<std::string> fields(const std::string& line) {
  std::vector<std::string> out;
  std::size_t k = 0;
  while (k < line.size()) {
    while (k < line.size() && (line[k] == ' ' || line[k] == '\t' || line[k] == '\r')) ++k;
    const std::size_t start = k;
    while (k < line.size() && line[k] != ' ' && line[k] != '\t' && line[k] != '\r') ++k;
    if (k > start) out.push_back(line.substr(start, k - start));
  }
  return out;
}

double number(const std::string& token, const std::string& file, std::size_t line, const char* what) {
  double v = 0.0;
  const char* first = token.data();
  if (*first == '+') ++first;  // from_chars takes no leading '+'
  const auto r = std::from_chars(first, token.data() + token.size(), v);
  if (r.ec != std::errc() || r.ptr != token.data() + token.size())
    throw ParseError(file, line, std::string(what) + " '" + token + "' is not a number");
  if (!std::isfinite(v)) throw ParseError(file, line, std::string(what) + " '" + token + "' is not finite");
  return v;
}

std::size_t wholeNumber(const std::string& token, const std::string& file, std::size_t line, const char* what) {
  std::size_t v = 0;
  const auto r = std::from_chars(token.data(), token.data() + token.size(), v);
  if (r.ec != std::errc() || r.ptr != token.data() + token.size())
    throw ParseError(file, line, std::string(what) + " '" + token + "' is not a whole number >= 0");
  return v;
}

// Opens `path` for the readers below; IoError naming the file and what it should have been.
std::ifstream openText(const std::string& path, const char* kind) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw IoError(std::string("cannot read ") + kind + " " + path + ": is a directory");
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw IoError(std::string("cannot open ") + kind + " " + path + ": " +
                  std::strerror(errno != 0 ? errno : ENOENT));
  return in;
}

// The trajectory pose whose stamp is nearest `t`, if within `tol`.
const StampedPose* poseAt(const Trajectory& t, double stamp, double tol) {
  const auto it = std::lower_bound(t.begin(), t.end(), stamp,
                                   [](const StampedPose& p, double s) { return p.stamp < s; });
  const StampedPose* best = nullptr;
  double best_d = tol;
  if (it != t.end() && std::abs(it->stamp - stamp) <= best_d) {
    best = &*it;
    best_d = std::abs(it->stamp - stamp);
  }
  if (it != t.begin() && std::abs(std::prev(it)->stamp - stamp) <= best_d) best = &*std::prev(it);
  return best;
}

}  // namespace

std::vector<Relation> readRelations(const std::string& path) {
  std::ifstream in = openText(path, "relations file");
  static const char* const kNames[8] = {"t1", "t2", "x", "y", "z", "roll", "pitch", "yaw"};
  std::vector<Relation> out;
  std::string line;
  BoundedLineReader lines(in, path);
  while (lines.next(line)) {
    const std::size_t n = lines.lineNumber();
    const std::vector<std::string> f = fields(line);
    if (f.empty() || f[0][0] == '#') continue;
    if (f.size() != 8)
      throw ParseError(path, n, "expected 8 fields (t1 t2 x y z roll pitch yaw), got " + std::to_string(f.size()));
    double v[8];
    for (int k = 0; k < 8; ++k) v[k] = number(f[k], path, n, kNames[k]);
    for (int k = 4; k < 7; ++k)
      if (std::abs(v[k]) > 1e-6)
        throw ParseError(path, n, std::string("not a planar relation: ") + kNames[k] + " = " + f[k] + " (must be 0)");
    if (v[0] == v[1]) throw ParseError(path, n, "t1 and t2 are the same stamp (" + f[0] + ")");
    out.push_back({v[0], v[1], Pose2(v[2], v[3], v[7]), n});
  }
  if (in.bad()) throw IoError("cannot read relations file " + path + ": " + std::strerror(errno));
  if (out.empty()) throw ParseError(path, 0, "no relations (an empty relations file)");
  return out;
}

std::vector<ScanMapRow> readScanMap(const std::string& path) {
  std::ifstream in = openText(path, "scan map");
  std::vector<ScanMapRow> out;
  std::unordered_set<double> raw;
  std::string line;
  BoundedLineReader lines(in, path);
  while (lines.next(line)) {
    const std::size_t n = lines.lineNumber();
    const std::vector<std::string> f = fields(line);
    if (f.empty() || f[0][0] == '#') continue;
    if (f.size() != 4)
      throw ParseError(path, n,
                       "expected 4 fields (index corrected_log_timestamp raw_ipc_timestamp raw_scan_index), got " +
                           std::to_string(f.size()));
    ScanMapRow r;
    r.index = wholeNumber(f[0], path, n, "index");
    r.corrected_stamp = number(f[1], path, n, "corrected_log_timestamp");
    r.raw_stamp = number(f[2], path, n, "raw_ipc_timestamp");
    r.raw_scan_index = wholeNumber(f[3], path, n, "raw_scan_index");
    r.line = n;
    if (r.index != out.size())
      throw ParseError(path, n, "index " + f[0] + " out of order (expected " + std::to_string(out.size()) + ")");
    if (!raw.insert(r.raw_stamp).second)
      throw ParseError(path, n, "raw_ipc_timestamp " + f[2] + " appears on an earlier row too");
    out.push_back(r);
  }
  if (in.bad()) throw IoError("cannot read scan map " + path + ": " + std::strerror(errno));
  if (out.empty()) throw ParseError(path, 0, "no rows (an empty scan map)");
  return out;
}

RelationError relationError(const Pose2& p1, const Pose2& p2, const Pose2& D) {
  const Pose2 delta = p1.inverse() * p2;
  const Pose2 carto = delta * D.inverse();
  RelationError e;
  e.trans_m = std::hypot(delta.x - D.x, delta.y - D.y);
  e.trans_cartographer_m = std::hypot(carto.x, carto.y);
  e.rot_rad = std::abs(wrapAngle(delta.theta - D.theta));
  return e;
}

void RelationOptions::validate() const {
  if (!(stamp_tolerance_s >= 0.0 && stamp_tolerance_s < 1e-3))
    throw InvalidArgument("RelationOptions::stamp_tolerance_s must be in [0, 1e-3) s, got " +
                          std::to_string(stamp_tolerance_s));
}

Moments momentsOf(const std::vector<double>& values) {
  Moments m{kNaN, kNaN};
  if (values.empty()) return m;
  const double n = static_cast<double>(values.size());
  m.mean = std::accumulate(values.begin(), values.end(), 0.0) / n;
  if (values.size() < 2) return m;
  double ss = 0.0;
  for (const double v : values) ss += (v - m.mean) * (v - m.mean);
  m.std = std::sqrt(ss / (n - 1.0));
  return m;
}

RelationReport evaluateRelations(const Trajectory& trajectory, const std::vector<Relation>& relations,
                                 const RelationOptions& options) {
  options.validate();
  for (std::size_t k = 1; k < trajectory.size(); ++k)
    if (!(trajectory[k].stamp > trajectory[k - 1].stamp))
      throw InvalidArgument("evaluateRelations: trajectory stamps are not strictly increasing at pose " +
                            std::to_string(k));
  RelationReport r;
  r.relations = relations.size();
  std::vector<double> trans, carto, rot, trans_sq, carto_sq, rot_sq;
  std::unordered_set<double> missing;
  for (std::size_t k = 0; k < relations.size(); ++k) {
    const Relation& rel = relations[k];
    const StampedPose* p1 = poseAt(trajectory, rel.t1, options.stamp_tolerance_s);
    const StampedPose* p2 = poseAt(trajectory, rel.t2, options.stamp_tolerance_s);
    if (!p1) missing.insert(rel.t1);
    if (!p2) missing.insert(rel.t2);
    if (!p1 || !p2) continue;
    const RelationError e = relationError(p1->pose, p2->pose, rel.D);
    r.per_relation.push_back({k, e});
    const double deg = radToDeg(e.rot_rad);
    trans.push_back(e.trans_m);
    carto.push_back(e.trans_cartographer_m);
    rot.push_back(deg);
    trans_sq.push_back(e.trans_m * e.trans_m);
    carto_sq.push_back(e.trans_cartographer_m * e.trans_cartographer_m);
    rot_sq.push_back(deg * deg);
  }
  r.used = r.per_relation.size();
  r.skipped = r.relations - r.used;
  r.missing_stamps = missing.size();
  r.trans_m = momentsOf(trans);
  r.trans_cartographer_m = momentsOf(carto);
  r.rot_deg = momentsOf(rot);
  r.trans_sq_m2 = momentsOf(trans_sq);
  r.trans_cartographer_sq_m2 = momentsOf(carto_sq);
  r.rot_sq_deg2 = momentsOf(rot_sq);
  r.trans_max_m = trans.empty() ? kNaN : *std::max_element(trans.begin(), trans.end());
  r.rot_max_deg = rot.empty() ? kNaN : *std::max_element(rot.begin(), rot.end());
  return r;
}

RawClockTrajectory toRawClock(const Trajectory& trajectory, const std::vector<ScanMapRow>& scan_map,
                              double tolerance_s) {
  if (scan_map.empty()) throw InvalidArgument("toRawClock: empty scan map");
  if (!(tolerance_s >= 0.0 && std::isfinite(tolerance_s)))
    throw InvalidArgument("toRawClock: the tolerance must be finite and >= 0");
  RawClockTrajectory out;
  out.by_index = false;
  for (std::size_t k = 1; k < scan_map.size(); ++k)
    if (!(scan_map[k].corrected_stamp > scan_map[k - 1].corrected_stamp)) out.by_index = true;
  // The corrected stamps, as a trajectory, to find a row by stamp the way evaluateRelations finds a pose.
  Trajectory rows;
  if (!out.by_index)
    for (const ScanMapRow& row : scan_map) rows.push_back({row.corrected_stamp, Pose2()});
  std::vector<bool> taken(scan_map.size(), false);
  for (const StampedPose& p : trajectory) {
    std::size_t row = scan_map.size();
    if (out.by_index) {
      if (p.stamp >= 0.0 && p.stamp == std::floor(p.stamp) && p.stamp < static_cast<double>(scan_map.size()))
        row = static_cast<std::size_t>(p.stamp);
    } else if (const StampedPose* hit = poseAt(rows, p.stamp, tolerance_s)) {
      row = static_cast<std::size_t>(hit - rows.data());
    }
    if (row == scan_map.size()) {
      ++out.unmapped;
      continue;
    }
    if (taken[row])
      throw InvalidArgument("toRawClock: two poses fall on scan-map row " + std::to_string(row) + " (line " +
                            std::to_string(scan_map[row].line) + ")");
    taken[row] = true;
    out.trajectory.push_back({scan_map[row].raw_stamp, p.pose});
  }
  std::sort(out.trajectory.begin(), out.trajectory.end(),
            [](const StampedPose& a, const StampedPose& b) { return a.stamp < b.stamp; });
  return out;
}

}  // namespace selfloc
