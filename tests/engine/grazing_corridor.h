#pragma once
// A simulated robot driving down a corridor with a forward laser that sees the corridor's walls only
// at grazing incidence (10-40 degrees), with range noise and a few centimetres of pose error: the
// conditions under which a vote grid built from a real log (Radish aces, intel) showed its walls as
// dotted lines. Shared by the vote grid and vectorizer tests.
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "engine/geometry/pose2.h"
#include "engine/geometry/segment.h"
#include "engine/grid/vote_grid.h"

namespace selfloc::testing {

struct GrazingCorridor {
  double half_width = 1.01;           // walls at y = +-half_width (off the cell lattice at 5 cm)
  double wall_x0 = -2.0, wall_x1 = 16.0;
  double fov = degToRad(40.0);        // the laser sees +-fov around the heading
  double angle_increment = degToRad(0.5);
  double max_range = 8.0;
  double range_sigma = 0.015;         // metres
  double pose_sigma = 0.02;           // metres, across the corridor (a reference pose's error)
  double step = 0.5;                  // metres between scans
  double x_end = 8.0;                 // the robot drives from x = 0 to here
  unsigned seed = 5;

  // The two walls, directed with the corridor on their left (engine/segment.h).
  std::vector<Segment> walls() const {
    return {{{wall_x1, half_width}, {wall_x0, half_width}}, {{wall_x0, -half_width}, {wall_x1, -half_width}}};
  }

  // Range from `p` along direction `d` to the nearest wall, or 0 when none is within max_range.
  double cast(const Vec2& p, const Vec2& d) const {
    double best = std::numeric_limits<double>::infinity();
    for (const Segment& w : walls()) {
      const Vec2 e = w.b - w.a;
      const double den = d.x() * e.y() - d.y() * e.x();
      if (std::abs(den) < 1e-12) continue;
      const Vec2 r = w.a - p;
      const double t = (r.x() * e.y() - r.y() * e.x()) / den, u = (r.x() * d.y() - r.y() * d.x()) / den;
      if (t > 0 && u >= 0 && u <= 1) best = std::min(best, t);
    }
    return best <= max_range ? best : 0.0;
  }

  // Drives the corridor and adds every scan to `grid`: the scan is simulated from the true pose and
  // voted at a pose displaced across the corridor by the pose error.
  void drive(VoteGrid& grid) const {
    std::mt19937 rng(seed);
    std::normal_distribution<double> range_noise(0.0, range_sigma), pose_noise(0.0, pose_sigma);
    const int n = static_cast<int>(std::lround(2.0 * fov / angle_increment)) + 1;
    for (double x = 0.0; x <= x_end + 1e-9; x += step) {
      const Pose2 truth(x, 0.0, 0.0);
      std::vector<float> ranges(static_cast<std::size_t>(n));
      for (int k = 0; k < n; ++k) {
        const double a = truth.theta - fov + k * angle_increment;
        const double r = cast(truth.translation(), {std::cos(a), std::sin(a)});
        ranges[static_cast<std::size_t>(k)] = r > 0 ? static_cast<float>(r + range_noise(rng)) : 0.0f;
      }
      const Pose2 voted(x, pose_noise(rng), 0.0);
      grid.addScan(voted, -fov, angle_increment, ranges);
    }
  }
};

// Options that reproduce the vote grid before surface links, neighbour support and the incidence
// margin (a fixed 0.1 m margin along every ray).
inline VoteGridOptions plainVoteOptions() {
  VoteGridOptions o;
  o.hit_margin = o.max_hit_margin = 0.1;
  o.max_surface_gap = 0.0;
  o.neighbour_support = false;
  return o;
}

// The corridor of `seed` driven into a default vote grid and into a plain one (the grid before its
// grazing-incidence measures), for the tests that compare the two.
struct DrivenCorridor {
  GrazingCorridor corridor;
  VoteGrid grid;
  VoteGrid plain{plainVoteOptions()};
};
inline DrivenCorridor driveCorridor(unsigned seed) {
  DrivenCorridor d;
  d.corridor.seed = seed;
  d.corridor.drive(d.grid);
  d.corridor.drive(d.plain);
  return d;
}

}  // namespace selfloc::testing
