#include "robot/io/trajectory.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numeric>
#include <utility>

#include "engine/error.h"
#include "robot/io/atomic_file.h"
#include "robot/io/line_reader.h"
#include "robot/io/report_json.h"

namespace selfloc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kFieldNames[8] = {"t", "x", "y", "z", "qx", "qy", "qz", "qw"};

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::vector<std::string> splitBlanks(const std::string& line) {
  std::vector<std::string> out;
  std::size_t k = 0;
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; };
  while (k < line.size()) {
    while (k < line.size() && blank(line[k])) ++k;
    const std::size_t start = k;
    while (k < line.size() && !blank(line[k])) ++k;
    if (k > start) out.push_back(line.substr(start, k - start));
  }
  return out;
}

// Parses a whole token as a number (a leading '+' allowed); false when it is not one.
bool parseNumber(const std::string& token, double& v) {
  const char* b = token.data();
  const char* e = b + token.size();
  if (b != e && *b == '+') ++b;
  const auto r = std::from_chars(b, e, v);
  return r.ec == std::errc() && r.ptr == e && b != e;
}

void checkSameSize(std::size_t a, std::size_t b, const char* what) {
  if (a != b)
    throw InvalidArgument(std::string(what) + ": the estimate has " + std::to_string(a) +
                          " entries but the reference " + std::to_string(b));
}

}  // namespace

// ---- TUM ----

std::string formatTum(const Trajectory& trajectory) {
  if (trajectory.empty()) throw InvalidArgument("cannot write an empty trajectory as TUM");
  std::string out = "# t x y z qx qy qz qw\n";
  out.reserve(out.size() + trajectory.size() * 80);
  char buf[256];
  for (std::size_t k = 0; k < trajectory.size(); ++k) {
    const StampedPose& p = trajectory[k];
    if (!std::isfinite(p.stamp) || !std::isfinite(p.pose.x) || !std::isfinite(p.pose.y) ||
        !std::isfinite(p.pose.theta))
      throw InvalidArgument("trajectory pose " + std::to_string(k) + " has a non-finite value");
    if (k > 0 && !(p.stamp > trajectory[k - 1].stamp))
      throw InvalidArgument("trajectory stamps must increase: pose " + std::to_string(k) + " has stamp " +
                            fmt("%.9f", p.stamp) + " after " + fmt("%.9f", trajectory[k - 1].stamp));
    const double h = 0.5 * p.pose.theta;
    std::snprintf(buf, sizeof buf, "%.9f %.6f %.6f 0.000000 0.000000 0.000000 %.6f %.6f\n", p.stamp, p.pose.x,
                  p.pose.y, std::sin(h), std::cos(h));
    out += buf;
  }
  return out;
}

void writeTum(const Trajectory& trajectory, const std::string& path) {
  writeFileAtomically(path, formatTum(trajectory));
}

Trajectory readTum(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw IoError("cannot read TUM trajectory " + path + ": is a directory");
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open TUM trajectory " + path + ": " + std::strerror(errno != 0 ? errno : ENOENT));

  Trajectory out;
  std::size_t previous_line = 0;
  std::string line;
  BoundedLineReader lines(in, path);
  while (lines.next(line)) {
    const std::size_t number = lines.lineNumber();
    const std::vector<std::string> f = splitBlanks(line);
    if (f.empty() || f[0][0] == '#') continue;
    if (f.size() != 8)
      throw ParseError(path, number, "expected 8 fields (t x y z qx qy qz qw), got " + std::to_string(f.size()));
    double v[8];
    for (int k = 0; k < 8; ++k) {
      if (!parseNumber(f[k], v[k]))
        throw ParseError(path, number, std::string("field ") + kFieldNames[k] + " '" + f[k] + "' is not a number");
      if (!std::isfinite(v[k]))
        throw ParseError(path, number, std::string("field ") + kFieldNames[k] + " '" + f[k] + "' is not finite");
      // A position beyond this squares to infinity in the ATE (or loses its centimetres): refused here.
      if (k >= 1 && k <= 3 && !(std::abs(v[k]) <= 1e8))
        throw ParseError(path, number, std::string("field ") + kFieldNames[k] + " '" + f[k] +
                                           "' is out of range (|" + kFieldNames[k] + "| <= 1e8 m)");
    }
    const double qx = v[4], qy = v[5], qz = v[6], qw = v[7];
    const double norm = std::sqrt(qx * qx + qy * qy + qz * qz + qw * qw);
    if (std::abs(norm - 1.0) > 1e-3)
      throw ParseError(path, number, "the quaternion (qx qy qz qw) has norm " + fmt("%.6g", norm) +
                                         ", not 1 (off by more than 1e-3)");
    if (std::abs(qx) > 1e-3 || std::abs(qy) > 1e-3)
      throw ParseError(path, number, "the quaternion is not a pure yaw rotation (qx = " + fmt("%.6g", qx) +
                                         ", qy = " + fmt("%.6g", qy) +
                                         "; a 2-D trajectory needs |qx|, |qy| <= 1e-3)");
    if (!out.empty() && !(v[0] > out.back().stamp))
      throw ParseError(path, number, "stamp " + f[0] + " is not after the previous pose's (" +
                                         fmt("%.9f", out.back().stamp) + " on line " +
                                         std::to_string(previous_line) + ")");
    out.push_back({v[0], Pose2(v[1], v[2], 2.0 * std::atan2(qz, qw))});
    previous_line = number;
  }
  if (in.bad()) throw IoError("cannot read TUM trajectory " + path + ": " + std::strerror(errno));
  if (out.empty()) throw ParseError(path, 0, "no poses (an empty TUM trajectory)");
  return out;
}

// ---- Alignment and errors ----

Pose2 alignSE2(const std::vector<Vec2>& estimate, const std::vector<Vec2>& reference) {
  checkSameSize(estimate.size(), reference.size(), "alignSE2");
  if (estimate.empty()) throw InvalidArgument("alignSE2: no points");
  const double n = static_cast<double>(estimate.size());
  Vec2 ce = Vec2::Zero(), cr = Vec2::Zero();
  for (std::size_t k = 0; k < estimate.size(); ++k) {
    ce += estimate[k];
    cr += reference[k];
  }
  ce /= n;
  cr /= n;
  double dot = 0.0, cross = 0.0;
  for (std::size_t k = 0; k < estimate.size(); ++k) {
    const Vec2 e = estimate[k] - ce, r = reference[k] - cr;
    dot += e.x() * r.x() + e.y() * r.y();
    cross += e.x() * r.y() - e.y() * r.x();
  }
  const double theta = (dot == 0.0 && cross == 0.0) ? 0.0 : std::atan2(cross, dot);
  const Pose2 rotation(0.0, 0.0, theta);
  const Vec2 t = cr - rotation.rotate(ce);
  return {t.x(), t.y(), theta};
}

double ate(const std::vector<Vec2>& estimate, const std::vector<Vec2>& reference, Pose2* alignment) {
  const Pose2 T = alignSE2(estimate, reference);
  if (alignment) *alignment = T;
  double sum = 0.0;
  for (std::size_t k = 0; k < estimate.size(); ++k) sum += (T.apply(estimate[k]) - reference[k]).squaredNorm();
  return std::sqrt(sum / static_cast<double>(estimate.size()));
}

RelativeErrors rpe(const std::vector<Pose2>& estimate, const std::vector<Pose2>& reference, double spacing) {
  checkSameSize(estimate.size(), reference.size(), "rpe");
  if (!(spacing > 0.0) || !std::isfinite(spacing))
    throw InvalidArgument("RPE spacing must be a finite number > 0, got " + fmt("%g", spacing));
  RelativeErrors r;
  double trans = 0.0, rot = 0.0;
  const std::size_t n = reference.size();
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t j = i + 1;
    while (j < n && std::hypot(reference[j].x - reference[i].x, reference[j].y - reference[i].y) < spacing) ++j;
    if (j >= n) continue;
    const Pose2 ref_rel = relativePose(reference[i], reference[j]);
    const Pose2 est_rel = relativePose(estimate[i], estimate[j]);
    const PoseError e = poseError(ref_rel, est_rel);
    trans += e.trans;
    rot += e.rot;
    ++r.pairs;
  }
  if (r.pairs == 0) {
    r.trans_m = r.rot_deg = kNaN;
  } else {
    r.trans_m = trans / static_cast<double>(r.pairs);
    r.rot_deg = radToDeg(rot / static_cast<double>(r.pairs));
  }
  return r;
}

AlignedErrors evaluateTrajectory(const Trajectory& estimate, const Trajectory& reference, double rpe_spacing) {
  if (!(rpe_spacing > 0.0) || !std::isfinite(rpe_spacing))
    throw InvalidArgument("RPE spacing must be a finite number > 0, got " + fmt("%g", rpe_spacing));
  for (std::size_t k = 1; k < reference.size(); ++k)
    if (!(reference[k].stamp > reference[k - 1].stamp))
      throw InvalidArgument("the reference trajectory's stamps are not strictly increasing (pose " +
                            std::to_string(k) + ")");

  // Each estimate pose with the reference pose of the nearest stamp, within the tolerance.
  struct Match {
    std::size_t ref, est;
    double dt;
  };
  std::vector<Match> matches;
  for (std::size_t e = 0; e < estimate.size(); ++e) {
    const double t = estimate[e].stamp;
    if (!std::isfinite(t)) continue;
    const auto it = std::lower_bound(reference.begin(), reference.end(), t,
                                     [](const StampedPose& p, double s) { return p.stamp < s; });
    std::size_t best = reference.size();
    double best_dt = std::numeric_limits<double>::infinity();
    if (it != reference.end()) {
      best = static_cast<std::size_t>(it - reference.begin());
      best_dt = std::abs(it->stamp - t);
    }
    if (it != reference.begin()) {
      const auto prev = std::prev(it);
      if (std::abs(prev->stamp - t) < best_dt) {
        best = static_cast<std::size_t>(prev - reference.begin());
        best_dt = std::abs(prev->stamp - t);
      }
    }
    if (best < reference.size() && best_dt <= kStampTolerance) matches.push_back({best, e, best_dt});
  }
  // In reference order; one estimate pose per reference pose (the nearest in stamp, then the first).
  std::stable_sort(matches.begin(), matches.end(), [](const Match& a, const Match& b) {
    return a.ref != b.ref ? a.ref < b.ref : a.dt < b.dt;
  });
  matches.erase(std::unique(matches.begin(), matches.end(), [](const Match& a, const Match& b) { return a.ref == b.ref; }),
                matches.end());
  if (matches.size() < 2)
    throw InvalidArgument("only " + std::to_string(matches.size()) + " of the " + std::to_string(estimate.size()) +
                          " estimate poses have a reference pose within 1 ms of their stamp (need at least 2)");

  std::vector<Vec2> est_xy, ref_xy;
  std::vector<Pose2> est_poses, ref_poses;
  for (const Match& m : matches) {
    est_poses.push_back(estimate[m.est].pose);
    ref_poses.push_back(reference[m.ref].pose);
    est_xy.push_back(est_poses.back().translation());
    ref_xy.push_back(ref_poses.back().translation());
  }
  AlignedErrors r;
  r.poses = matches.size();
  r.ate_rmse_m = ate(est_xy, ref_xy, &r.alignment);
  const RelativeErrors rel = rpe(est_poses, ref_poses, rpe_spacing);
  r.rpe_trans_m = rel.trans_m;
  r.rpe_rot_deg = rel.rot_deg;
  r.rpe_pairs = rel.pairs;
  return r;
}

void writeErrorFields(Json& j, const AlignedErrors& e) {
  j["poses"] = e.poses;
  j["ate_rmse_m"] = reportNumber(e.ate_rmse_m);
  j["rpe_trans_m"] = reportNumber(e.rpe_trans_m);
  j["rpe_rot_deg"] = reportNumber(e.rpe_rot_deg);
  j["rpe_pairs"] = e.rpe_pairs;
}

// ---- Reference trajectories ----

namespace {
// True when the log's FLASER stamps are all finite and strictly increasing (then they are the stamps).
bool logStampsUsable(const laser::CarmenLog& log) {
  const auto& s = log.scans;
  for (std::size_t k = 0; k < s.size(); ++k)
    if (!std::isfinite(s[k].stamp) || (k > 0 && !(s[k].stamp > s[k - 1].stamp))) return false;
  return true;
}
}  // namespace

std::vector<double> scanStamps(const laser::CarmenLog& log) {
  const bool usable = logStampsUsable(log);
  std::vector<double> out(log.scans.size());
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = usable ? log.scans[k].stamp : static_cast<double>(k);
  return out;
}

double scanStamp(const laser::CarmenLog& log, std::size_t i) {
  if (i >= log.scans.size())
    throw InvalidArgument("scan " + std::to_string(i) + " is out of range: " + log.path + " has " +
                          std::to_string(log.scans.size()) + " scans");
  return logStampsUsable(log) ? log.scans[i].stamp : static_cast<double>(i);
}

Trajectory referenceTrajectory(const laser::CarmenLog& log) {
  const std::vector<double> stamps = scanStamps(log);
  Trajectory out;
  out.reserve(log.scans.size());
  for (std::size_t k = 0; k < log.scans.size(); ++k) out.push_back({stamps[k], log.scans[k].pose});
  return out;
}

}  // namespace selfloc
