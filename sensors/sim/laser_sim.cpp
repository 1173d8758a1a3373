// The laser simulator: exact ray casting against a floor plan's segments, and a robot that drives the
// plan's route with drifting odometry, producing a CARMEN log whose FLASER poses are the truth.
#include "sensors/sim/laser_sim.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "engine/error.h"

namespace selfloc::sim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kRangeMin = 0.05;
constexpr double kSentinelExtra = 10.0;  // no-hit rays read max_range + this
constexpr double kOdomLead = 0.005;      // seconds an ODOM line precedes its FLASER line

double cross(const Vec2& u, const Vec2& v) { return u.x() * v.y() - u.y() * v.x(); }

double pointSegmentDistance(const Vec2& p, const Segment& s) {
  const Vec2 e = s.b - s.a;
  const double len2 = e.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - s.a).dot(e) / len2, 0.0, 1.0) : 0.0;
  return (s.a + t * e - p).norm();
}

// Whether two closed segments share a point (touching counts: a route grazing a wall end is a plan error).
bool segmentsIntersect(const Segment& p, const Segment& q) {
  constexpr double eps = 1e-12;
  const Vec2 r = p.b - p.a, s = q.b - q.a, w = q.a - p.a;
  const double denom = cross(r, s);
  const double scale = std::max(1.0, r.norm() * s.norm());
  if (std::abs(denom) <= eps * scale) {
    if (std::abs(cross(w, r)) > eps * std::max(1.0, r.norm() * w.norm())) return false;  // parallel, apart
    const double rr = r.squaredNorm();
    if (rr == 0.0) return pointSegmentDistance(p.a, q) <= eps;
    // Collinear: overlap of the parameter intervals of q's end points along p.
    const double t0 = w.dot(r) / rr, t1 = (q.b - p.a).dot(r) / rr;
    return std::max(t0, t1) >= -eps && std::min(t0, t1) <= 1.0 + eps;
  }
  const double t = cross(w, s) / denom, u = cross(w, r) / denom;
  return t >= -eps && t <= 1.0 + eps && u >= -eps && u <= 1.0 + eps;
}

// splitmix64: turns (seed, scan index) into independent-looking per-scan noise seeds, so scan k's noise
// does not depend on how many draws earlier scans made.
std::uint32_t mixSeed(std::uint32_t seed, std::uint64_t index) {
  std::uint64_t z = (static_cast<std::uint64_t>(seed) << 32) ^ index;
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return static_cast<std::uint32_t>((z ^ (z >> 31)) >> 16);
}

void checkScanOptions(const LaserSimOptions& o) {
  if (o.rays < 2) throw InvalidArgument("laser sim: rays must be >= 2");
  if (!(o.max_range > 0.0) || !std::isfinite(o.max_range)) throw InvalidArgument("laser sim: max_range must be > 0");
  if (!(o.range_noise >= 0.0)) throw InvalidArgument("laser sim: range_noise must be >= 0");
}

void checkRouteOptions(const LaserSimOptions& o) {
  checkScanOptions(o);
  if (!(o.speed > 0.0)) throw InvalidArgument("laser sim: speed must be > 0");
  if (!(o.scan_spacing > 0.0)) throw InvalidArgument("laser sim: scan_spacing must be > 0");
  if (!(o.turn_rate > 0.0)) throw InvalidArgument("laser sim: turn_rate must be > 0");
  if (!(o.turn_scan_step_deg > 0.0)) throw InvalidArgument("laser sim: turn_scan_step_deg must be > 0");
  if (!(o.odom_trans_noise >= 0.0) || !(o.odom_rot_noise >= 0.0) || !std::isfinite(o.odom_heading_drift)) {
    throw InvalidArgument("laser sim: odometry noise must be >= 0 and the drift finite");
  }
  if (o.passes < 1) throw InvalidArgument("laser sim: passes must be >= 1");
}

// Ray indices k of the fan whose angle lies in [lo, hi] (radians, robot frame), widened by one ray on
// each side: the exact intersection test decides, the interval only saves work.
std::pair<std::size_t, std::size_t> rayRange(const laser::LaserScan& scan, double lo, double hi) {
  const double n = static_cast<double>(scan.size());
  const double k0 = std::ceil((lo - scan.angle_min) / scan.angle_increment) - 1.0;
  const double k1 = std::floor((hi - scan.angle_min) / scan.angle_increment) + 1.0;
  if (k1 < 0.0 || k0 > n - 1.0 || k0 > k1) return {1, 0};  // empty
  return {static_cast<std::size_t>(std::max(k0, 0.0)), static_cast<std::size_t>(std::min(k1, n - 1.0))};
}

// A leg of the route: drive from `from` to `to` with the door state of `pass`.
struct Leg {
  Vec2 from, to;
  int pass = 0;
};

// The robot driving the route: true pose, odometry pose, clock, and the log being written.
class RouteDriver {
 public:
  RouteDriver(const LaserSimOptions& options, Pose2 start)
      : opt_(options), truth_(start), odom_(start), rng_(options.seed) {}

  void scanNow(const std::vector<Segment>& obstacles) {
    laser::LogScan ls;
    ls.scan = castScan(obstacles, truth_, opt_, mixSeed(opt_.seed, log_.scans.size()));
    ls.scan.stamp = clock_ + kOdomLead;
    ls.stamp = ls.scan.stamp;
    ls.pose = truth_;
    ls.odom = odom_;
    for (const double r : ls.scan.ranges) log_.largest_range = std::max(log_.largest_range, r);
    log_.scans.push_back(std::move(ls));
    laser::OdomReading od;
    od.odom = odom_;
    od.tv = tv_;
    od.rv = rv_;
    od.stamp = clock_;
    log_.odom.push_back(od);
    since_scan_ = 0.0;
    moved_since_scan_ = false;
  }

  // Turns in place to `heading`, scanning every ~turn_scan_step_deg and at the end of the turn.
  void turnTo(double heading, const std::vector<Segment>& obstacles) {
    const double delta = wrapAngle(heading - truth_.theta);
    if (std::abs(delta) < 1e-9) return;
    // A scan on arrival too, so every increment between scans is a pure drive or a pure turn.
    if (moved_since_scan_) scanNow(obstacles);
    const double step_max = degToRad(opt_.turn_scan_step_deg);
    const int steps = std::max(1, static_cast<int>(std::ceil(std::abs(delta) / step_max - 1e-9)));
    const double step = delta / steps;
    const double start = truth_.theta;
    for (int i = 1; i <= steps; ++i) {
      // The true heading from the start and the index, so rounding does not accumulate over steps.
      truth_ = Pose2(truth_.x, truth_.y, i == steps ? heading : start + step * i);
      const double noisy = step + opt_.odom_rot_noise * std::abs(step) * unit_(rng_);
      odom_ = odom_ * Pose2(0.0, 0.0, noisy);
      clock_ += std::abs(step) / opt_.turn_rate;
      tv_ = 0.0;
      rv_ = step > 0 ? opt_.turn_rate : -opt_.turn_rate;
      moved_since_scan_ = true;
      scanNow(obstacles);
    }
  }

  // Drives straight to `to` (already facing it), scanning every scan_spacing metres driven.
  void driveTo(const Vec2& from, const Vec2& to, const std::vector<Segment>& obstacles) {
    const double length = (to - from).norm();
    const Vec2 dir = (to - from) / length;
    double done = 0.0;
    bool arrived = false;
    while (!arrived) {
      const double to_scan = opt_.scan_spacing - since_scan_;
      arrived = length - done <= to_scan;
      const double step = arrived ? length - done : to_scan;
      done = arrived ? length : done + step;
      since_scan_ += step;
      // Position from the leg's start, not by accumulation: the route passes its waypoints exactly.
      const Vec2 p = arrived ? to : Vec2(from + done * dir);
      truth_ = Pose2(p.x(), p.y(), truth_.theta);
      const double noisy = step * (1.0 + opt_.odom_trans_noise * unit_(rng_));
      odom_ = odom_ * Pose2(noisy, 0.0, opt_.odom_heading_drift * step);
      clock_ += step / opt_.speed;
      tv_ = opt_.speed;
      rv_ = 0.0;
      moved_since_scan_ = true;
      if (since_scan_ >= opt_.scan_spacing - 1e-9) scanNow(obstacles);
    }
  }

  void finish(const std::vector<Segment>& obstacles) {
    if (moved_since_scan_) scanNow(obstacles);
  }

  const Pose2& truth() const { return truth_; }
  laser::CarmenLog& log() { return log_; }

 private:
  const LaserSimOptions& opt_;
  Pose2 truth_, odom_;
  std::mt19937 rng_;
  // Always N(0, 1) scaled by the option, so a zero noise option draws (and stays deterministic) too.
  std::normal_distribution<double> unit_{0.0, 1.0};
  double clock_ = 0.0;
  double since_scan_ = 0.0;  // metres driven since the last scan
  bool moved_since_scan_ = false;
  double tv_ = 0.0, rv_ = 0.0;
  laser::CarmenLog log_;
};

}  // namespace

laser::LaserScan castScan(const std::vector<Segment>& obstacles, const Pose2& pose,
                          const LaserSimOptions& options, std::uint32_t noise_seed) {
  checkScanOptions(options);
  laser::LaserScan scan;
  laser::setCarmenFan(scan, options.rays);
  scan.range_min = kRangeMin;
  scan.range_max = options.max_range;
  const std::size_t n = scan.size();

  // World directions of the rays, computed once per scan rather than once per (ray, segment).
  std::vector<Vec2> dirs(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double a = pose.theta + scan.angle(k);
    dirs[k] = Vec2(std::cos(a), std::sin(a));
  }
  std::vector<double> nearest(n, std::numeric_limits<double>::infinity());
  const Vec2 origin = pose.translation();

  const auto castAgainst = [&](const Vec2& a, const Vec2& e, std::size_t k0, std::size_t k1) {
    const double e_len = e.norm();
    for (std::size_t k = k0; k <= k1; ++k) {
      const double denom = cross(dirs[k], e);
      if (std::abs(denom) <= 1e-12 * e_len) continue;  // parallel: a grazing ray hits the neighbours
      const double t = cross(a, e) / denom;
      const double s = cross(a, dirs[k]) / denom;
      // A sliver of tolerance on s so a ray through the joint of two walls cannot slip between them.
      if (t > 1e-9 && s >= -1e-9 && s <= 1.0 + 1e-9 && t < nearest[k]) nearest[k] = t;
    }
  };

  for (const auto& seg : obstacles) {
    if (pointSegmentDistance(origin, seg) > options.max_range) continue;
    const Vec2 a = seg.a - origin, b = seg.b - origin;
    const Vec2 e = b - a;
    if (e.squaredNorm() == 0.0) continue;
    const double turn = cross(a, b);
    if (std::abs(turn) <= 1e-12 * std::max(1.0, a.norm() * b.norm())) {
      // The segment lies on a line through the robot: no ray can cross it except one along it, which is
      // parallel; test every ray anyway in case the robot stands on it (the exact test decides).
      castAgainst(a, e, 0, n - 1);
      continue;
    }
    // The segment subtends an angle below pi: [lo, hi] counter-clockwise, in the robot frame.
    double lo = wrapAngle(std::atan2(a.y(), a.x()) - pose.theta);
    double hi = wrapAngle(std::atan2(b.y(), b.x()) - pose.theta);
    if (turn < 0) std::swap(lo, hi);
    if (hi < lo) hi += 2.0 * kPi;
    // The fan lies in [-pi/2, pi/2]; an interval reaching past pi also covers angles near -pi.
    for (const double shift : {0.0, -2.0 * kPi}) {
      const auto [k0, k1] = rayRange(scan, lo + shift, hi + shift);
      if (k0 <= k1) castAgainst(a, e, k0, k1);
    }
  }

  std::mt19937 rng(noise_seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  scan.ranges.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double noise = options.range_noise > 0.0 ? options.range_noise * unit(rng) : 0.0;
    if (nearest[k] > options.max_range) {
      scan.ranges[k] = options.max_range + kSentinelExtra;
    } else {
      scan.ranges[k] = std::max(0.0, nearest[k] + noise);  // CARMEN readers reject negative ranges
    }
  }
  return scan;
}

laser::CarmenLog simulateLog(const FloorPlan& plan, const LaserSimOptions& options) {
  checkRouteOptions(options);

  // One obstacle list per door state; a pass uses state pass % count.
  std::vector<std::vector<Segment>> states;
  if (options.closed_doors_per_pass.empty()) {
    states.push_back(plan.obstacles({}));
  } else {
    for (const auto& closed : options.closed_doors_per_pass) states.push_back(plan.obstacles(closed));
  }

  const auto& wp = plan.waypoints;
  std::vector<Leg> legs;
  for (int pass = 0; pass < options.passes; ++pass) {
    if (pass > 0 && !wp.empty()) legs.push_back({wp.back(), wp.front(), pass});  // back to the start
    for (std::size_t i = 1; i < wp.size(); ++i) legs.push_back({wp[i - 1], wp[i], pass});
  }
  std::erase_if(legs, [](const Leg& l) { return (l.to - l.from).norm() < 1e-9; });
  if (legs.empty()) throw InvalidArgument("laser sim: the route needs at least two distinct waypoints");

  for (std::size_t i = 0; i < legs.size(); ++i) {
    const Segment path{legs[i].from, legs[i].to};
    for (const auto& obstacle : states[legs[i].pass % states.size()]) {
      if (segmentsIntersect(path, obstacle)) {
        throw InvalidArgument("laser sim: in pass " + std::to_string(legs[i].pass) + " the route from (" +
                              std::to_string(path.a.x()) + ", " + std::to_string(path.a.y()) + ") to (" +
                              std::to_string(path.b.x()) + ", " + std::to_string(path.b.y()) +
                              ") crosses an obstacle (a wall, a box or a closed door)");
      }
    }
  }

  const auto heading = [](const Leg& l) { return std::atan2(l.to.y() - l.from.y(), l.to.x() - l.from.x()); };
  RouteDriver driver(options, Pose2(legs.front().from.x(), legs.front().from.y(), heading(legs.front())));
  driver.scanNow(states[legs.front().pass % states.size()]);
  for (const auto& leg : legs) {
    const auto& obstacles = states[leg.pass % states.size()];
    driver.turnTo(heading(leg), obstacles);
    driver.driveTo(leg.from, leg.to, obstacles);
  }
  driver.finish(states[legs.back().pass % states.size()]);

  laser::CarmenLog log = std::move(driver.log());
  log.path = "<simulated>";
  log.frontlaser_offset = 0.0;
  log.max_range = options.max_range;
  return log;
}

}  // namespace selfloc::sim
