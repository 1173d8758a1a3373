#pragma once
// Synthetic omnidirectional-edge drives for the tracking and localization tests: a plan of walls whose
// vertical edges are the landmarks, a true trajectory, and per frame the azimuths (with noise, misses,
// clutter and edges missing from the map) and floor-contact distances a detector would report, plus the
// noisy dead-reckoned odometry. Geometry only: no images.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <random>
#include <vector>

#include "engine/geometry/pose2.h"
#include "sensors/omni/edge_tracker.h"

namespace selfloc::omni::synth {

struct Seg {
  Vec2 a, b;
};

struct World {
  std::vector<Seg> walls;     // what occludes
  std::vector<Vec2> edges;    // every vertical edge (the map's landmarks)
  std::vector<Vec2> unmapped; // vertical edges that are in the world but not in the map
};

// An axis-aligned solid block (a wall piece, a jamb, a pillar): four sides, four vertical edges.
inline void addBlock(World& w, double x0, double y0, double x1, double y1) {
  const Vec2 c[4] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  for (int i = 0; i < 4; ++i) {
    w.walls.push_back({c[i], c[(i + 1) % 4]});
    w.edges.push_back(c[i]);
  }
}

// Strict crossing of segment p-q with s (ignoring touches at q, the edge itself).
inline bool crosses(const Vec2& p, const Vec2& q, const Seg& s) {
  auto cross = [](const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); };
  const Vec2 r = q - p, e = s.b - s.a;
  const double den = cross(r, e);
  if (std::abs(den) < 1e-12) return false;
  const double t = cross(s.a - p, e) / den, u = cross(s.a - p, r) / den;
  return t > 1e-9 && t < 1.0 - 1e-6 && u > 1e-9 && u < 1.0 - 1e-9;
}

inline bool visible(const World& w, const Vec2& from, const Vec2& edge) {
  for (const Seg& s : w.walls)
    if (crosses(from, edge, s)) return false;
  return true;
}

// Two rooms [0, 5] x [0, 4] and [5.1, 10] x [0, 4] joined by a 0.1 m thick wall with two doors
// (y 0.7-1.6 and 2.5-3.4), a pillar in each room, and two unmapped edges (a cupboard).
inline World twoRooms() {
  World w;
  auto thin = [&](Vec2 a, Vec2 b) { w.walls.push_back({a, b}); };
  thin({0, 0}, {10, 0});
  thin({10, 0}, {10, 4});
  thin({10, 4}, {0, 4});
  thin({0, 4}, {0, 0});
  for (Vec2 c : {Vec2(0, 0), Vec2(10, 0), Vec2(10, 4), Vec2(0, 4)}) w.edges.push_back(c);
  addBlock(w, 5.0, 0.0, 5.1, 0.7);
  addBlock(w, 5.0, 1.6, 5.1, 2.5);
  addBlock(w, 5.0, 3.4, 5.1, 4.0);
  addBlock(w, 2.3, 1.8, 2.6, 2.1);
  addBlock(w, 7.4, 2.2, 7.7, 2.5);
  w.unmapped = {{1.2, 3.95}, {1.9, 3.95}};
  return w;
}

// A corridor past a row of door frames: a thin wall along y = 1.2 with 0.9 m openings every 1.6 m,
// each wall piece's two ends the frames of the doors beside it; the robot drives along y = 0 (the
// opposite wall at y = -1.2 is blank).
inline World doorRow() {
  World w;
  w.walls.push_back({{-2, -1.2}, {14, -1.2}});
  for (int k = 0; k < 8; ++k) {
    const Vec2 a(1.6 * k, 1.2), b(1.6 * k + 0.7, 1.2);
    w.walls.push_back({a, b});
    w.edges.push_back(a);
    w.edges.push_back(b);
  }
  return w;
}

// The true poses along a polyline, one every `step_m`, heading along the path.
inline std::vector<Pose2> polylinePoses(const std::vector<Vec2>& pts, double step_m) {
  std::vector<Pose2> out;
  double carry = 0.0;
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    const Vec2 d = pts[i + 1] - pts[i];
    const double len = d.norm(), th = std::atan2(d.y(), d.x());
    for (double s = carry; s < len; s += step_m) out.emplace_back(pts[i].x() + d.x() / len * s, pts[i].y() + d.y() / len * s, th);
    carry = std::fmod(carry - len, step_m);
    if (carry < 0) carry += step_m;
  }
  return out;
}

struct DetectorNoise {
  double azimuth_sigma_rad = 0.3 * std::numbers::pi / 180.0;
  double miss_probability = 0.15;
  double clutter_per_frame = 2.0;  // Poisson
  double max_range_m = 7.0;
  double distance_max_m = 2.0;     // floor contact imaged within this distance
  double distance_sigma_rel = 0.01;
  double merge_rad = 1.5 * std::numbers::pi / 180.0;  // a farther edge this close to a nearer one is not seen apart
};

struct OdometryNoiseModel {
  double scale = 1.03;               // systematic
  double yaw_drift_per_m = 0.02;     // systematic, rad per metre
  double trans_sigma_per_m = 0.01;   // random
  double rot_sigma_rad = 0.002;      // random, per increment
};

struct Frame {
  double t = 0.0;
  Pose2 truth;
  Pose2 odometry;
  std::vector<EdgeObservation> edges;
  std::vector<int> truth_edge;  // per detection: index into world.edges, -1 for clutter or unmapped
};

// `carried_at`: the robot is carried (kidnapped) between frames carried_at - 1 and carried_at: the true
// poses jump there, the odometry sees no motion (0: never).
inline std::vector<Frame> simulate(const World& w, const std::vector<Pose2>& truth, const DetectorNoise& dn,
                                   const OdometryNoiseModel& on, unsigned seed, std::size_t carried_at = 0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::poisson_distribution<int> clutter(dn.clutter_per_frame);
  std::vector<Frame> out;
  Pose2 odo;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    Frame f;
    f.t = 0.5 * static_cast<double>(k);
    f.truth = truth[k];
    if (k > 0) {
      const Pose2 inc = k == carried_at ? Pose2() : relativePose(truth[k - 1], truth[k]);
      const double len = std::hypot(inc.x, inc.y);
      // The draws in a fixed order (heading, y, x: the order GCC evaluated the constructor's arguments
      // in); inside one call's arguments the order is unspecified, and clang's differed: another drive.
      const double n_theta = N(rng), n_y = N(rng), n_x = N(rng);
      const Pose2 noisy(inc.x * on.scale + on.trans_sigma_per_m * len * n_x,
                        inc.y * on.scale + on.trans_sigma_per_m * len * n_y,
                        inc.theta + on.yaw_drift_per_m * len + on.rot_sigma_rad * n_theta);
      odo = odo * noisy;
    }
    f.odometry = odo;
    // The visible edges, then those the detector can tell apart (the nearer of two close ones wins).
    struct Seen {
      double az, r;
      int id;
    };
    std::vector<Seen> seen;
    auto look = [&](const Vec2& e, int id) {
      const Vec2 p = truth[k].inverse().apply(e);
      const double r = p.norm();
      if (r > dn.max_range_m || r < 0.2 || !visible(w, truth[k].translation(), e)) return;
      seen.push_back({std::atan2(p.y(), p.x()), r, id});
    };
    for (std::size_t i = 0; i < w.edges.size(); ++i) look(w.edges[i], static_cast<int>(i));
    for (const Vec2& e : w.unmapped) look(e, -1);
    auto see = [&](const Seen& s) {
      for (const Seen& o : seen)
        if (o.r < s.r && std::abs(wrapAngle(o.az - s.az)) < dn.merge_rad) return;
      if (U(rng) < dn.miss_probability) return;
      const double r = s.r;
      EdgeObservation z;
      z.azimuth_rad = wrapAngle(s.az + dn.azimuth_sigma_rad * N(rng));
      if (r < dn.distance_max_m) z.distance_m = r * (1.0 + dn.distance_sigma_rel * N(rng));
      f.edges.push_back(z);
      f.truth_edge.push_back(s.id);
    };
    for (const Seen& s : seen) see(s);
    const int nc = clutter(rng);
    for (int c = 0; c < nc; ++c) {
      EdgeObservation z;
      z.azimuth_rad = wrapAngle(2.0 * std::numbers::pi * U(rng));
      if (U(rng) < 0.3) z.distance_m = 0.5 + 3.0 * U(rng);
      f.edges.push_back(z);
      f.truth_edge.push_back(-1);
    }
    // Detectors report in azimuth order, not in map order.
    std::vector<std::size_t> idx(f.edges.size());
    for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return f.edges[a].azimuth_rad < f.edges[b].azimuth_rad; });
    Frame g = f;
    for (std::size_t i = 0; i < idx.size(); ++i) {
      g.edges[i] = f.edges[idx[i]];
      g.truth_edge[i] = f.truth_edge[idx[i]];
    }
    out.push_back(std::move(g));
  }
  return out;
}

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n == 0 ? 0.0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

}  // namespace selfloc::omni::synth
