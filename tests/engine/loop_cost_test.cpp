// The loop search's work per scan must not grow with the log (issue 14): a robot that drives the same
// loop lap after lap revisits every place, and once every candidate slot is taken (three older laps),
// a lap must cost the loop search what the one before did. Counted work (LoopEndWork), not time: the matches,
// point refinements, submaps, relocalizations and the old scans in the relocalization maps built.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "engine/mapping/integrator.h"
#include "test_maps.h"

namespace selfloc {
namespace {

// The partial map a robot at `pose` sees in `walls`: each wall's visible piece (from its first to its
// last return, directed like the wall) and the free space, in the robot's frame.
PartialMap scanAt(const std::vector<Segment>& walls, const Pose2& pose) {
  PartialMap m;
  m.free_space = testing::castFreeSpace(walls, pose);
  const Pose2 to_robot = pose.inverse();
  for (const Segment& w : walls) {
    const Vec2 dir = (w.b - w.a).normalized(), normal(-dir.y(), dir.x());
    double lo = 1e9, hi = -1e9;  // along the wall, from w.a
    for (std::size_t k = 0; k < m.free_space.range.size(); ++k) {
      const double r = m.free_space.range[k];
      if (r <= 0) continue;
      const double a = pose.theta + m.free_space.angle_min + static_cast<double>(k) * m.free_space.angle_increment;
      const Vec2 p = pose.translation() + r * Vec2(std::cos(a), std::sin(a));
      const double t = (p - w.a).dot(dir);
      if (std::abs((p - w.a).dot(normal)) > 1e-4 || t < -1e-6 || t > (w.b - w.a).norm() + 1e-6) continue;
      lo = std::min(lo, t), hi = std::max(hi, t);
    }
    if (hi - lo < 0.3) continue;  // a few returns are no segment
    m.segments.push_back(Segment{w.a + lo * dir, w.a + hi * dir}.transformed(to_robot));
  }
  return m;
}

// `laps` laps of a 14 m loop around the pillar of the irregular room: 0.5 m steps along the legs,
// turning left in three 30 degree steps at each corner (the third the next leg's first).
std::vector<Pose2> laps(int n) {
  const std::vector<Vec2> corners = {{1, 1}, {5, 1}, {5, 4}, {1, 4}};
  std::vector<Pose2> truth;
  for (int lap = 0; lap < n; ++lap)
    for (std::size_t c = 0; c < corners.size(); ++c) {
      const Vec2 a = corners[c], b = corners[(c + 1) % corners.size()];
      const double heading = std::atan2(b.y() - a.y(), b.x() - a.x());
      const int steps = static_cast<int>(std::lround((b - a).norm() / 0.5));
      for (int s = 0; s < steps; ++s) truth.emplace_back(a.x() + (b.x() - a.x()) * s / steps, a.y() + (b.y() - a.y()) * s / steps, heading);
      for (int t = 1; t < 3; ++t) truth.emplace_back(b.x(), b.y(), heading + t * std::numbers::pi / 6);
    }
  return truth;
}

LoopEndWork sum(const std::vector<LoopEndWork>& w, std::size_t first, std::size_t last) {
  LoopEndWork s;
  for (std::size_t k = first; k < last; ++k) {
    s.matches += w[k].matches, s.verifications += w[k].verifications, s.point_maps += w[k].point_maps;
    s.localizations += w[k].localizations, s.localizer_builds += w[k].localizer_builds;
    s.localizer_scans += w[k].localizer_scans;
  }
  return s;
}

TEST(LoopCost, TheLastLapCostsTheLoopSearchWhatTheOneBeforeDid) {
  const std::vector<Segment> walls = testing::irregularRoom();
  const int n_laps = 5;
  const std::vector<Pose2> truth = laps(n_laps);
  const std::size_t per_lap = truth.size() / n_laps;
  std::vector<PartialMap> maps;
  for (const Pose2& p : truth) maps.push_back(scanAt(walls, p));
  // Odometry 2% long and turning 0.4 degree left per step: laps apart by tens of centimetres and
  // degrees, so the loops must be found, not assumed.
  ScanOdometry odom;
  for (std::size_t k = 0; k + 1 < truth.size(); ++k) {
    const Pose2 step = truth[k].inverse() * truth[k + 1];
    odom.increments.push_back(Pose2(1.02 * step.x, 1.02 * step.y, step.theta + degToRad(0.4)));
    odom.measured.push_back(true);
  }
  IntegrateOptions o;
  o.threads = 1;
  const IntegrationResult r = integrate(maps, odom, o);
  ASSERT_EQ(r.loop_work.size(), truth.size());
  ASSERT_GT(r.loops, 0u);
  // The loops closed: every pose where the truth is, seen from the first.
  for (std::size_t k = 0; k < truth.size(); ++k) {
    const Pose2 t = truth[0].inverse() * truth[k];
    EXPECT_LT((r.poses[k].translation() - t.translation()).norm(), 0.1) << "scan " << k;
  }
  const LoopEndWork before = sum(r.loop_work, 3 * per_lap, 4 * per_lap);
  const LoopEndWork last = sum(r.loop_work, (n_laps - 1) * per_lap, truth.size());
  const auto bounded = [](std::size_t later, std::size_t earlier, const char* what) {
    EXPECT_LE(static_cast<double>(later), 1.5 * static_cast<double>(earlier) + 2) << what << ": last lap against the one before";
  };
  bounded(last.matches, before.matches, "matches");
  bounded(last.verifications, before.verifications, "verifications");
  bounded(last.point_maps, before.point_maps, "point maps");
  bounded(last.localizations, before.localizations, "relocalizations");
  bounded(last.localizer_scans, before.localizer_scans, "old scans in the relocalization maps");
  std::printf("per lap: fourth / fifth: matches %zu / %zu, verifications %zu / %zu, point maps %zu / %zu, "
              "relocalizations %zu / %zu, localizer scans %zu / %zu\n",
              before.matches, last.matches, before.verifications, last.verifications, before.point_maps,
              last.point_maps, before.localizations, last.localizations, before.localizer_scans, last.localizer_scans);
}

}  // namespace
}  // namespace selfloc
