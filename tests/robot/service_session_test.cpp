// The session (tracking + relocalization) on the simulated office, without gRPC; the map's wall
// points; the scan checks; the percentiles.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "engine/error.h"
#include "robot/service/latency_stats.h"
#include "robot/service/localization_session.h"
#include "service_fixture.h"

namespace selfloc {
namespace {

using service::EstimateKind;

TEST(ServiceSession, TracksTheOfficeLogWithinCentimetresOfTheTruth) {
  const auto& log = testing::officeLog();
  service::LocalizationSession session(testing::officeMap(), {});
  const std::size_t frames = std::min<std::size_t>(log.scans.size(), 120);
  std::size_t tracked = 0, relocalized = 0;
  double worst = 0;
  for (std::size_t k = 0; k < frames; ++k) {
    service::SessionFrame f;
    f.scan = log.scans[k].scan;
    f.odometry = log.scans[k].odom;
    const service::SessionEstimate e = session.process(f);
    if (k < 2) {  // relocalize_min_scans: the first relocalization takes three frames
      EXPECT_EQ(e.kind, EstimateKind::Lost) << "frame " << k;
      EXPECT_FALSE(e.pose);
      continue;
    }
    ASSERT_NE(e.kind, EstimateKind::Lost) << "frame " << k;
    ASSERT_TRUE(e.pose);
    // The map is in the log's frame (built from its reference poses): no alignment needed.
    const double err = std::hypot(e.pose->x - log.scans[k].pose.x, e.pose->y - log.scans[k].pose.y);
    const double rot = std::abs(wrapAngle(e.pose->theta - log.scans[k].pose.theta));
    EXPECT_LT(err, 0.1) << "frame " << k << " " << service::kindName(e.kind);
    EXPECT_LT(rot, degToRad(2.0)) << "frame " << k;
    worst = std::max(worst, err);
    tracked += e.kind == EstimateKind::Tracked;
    relocalized += e.kind == EstimateKind::Relocalized;
    if (k == 2) {
      EXPECT_EQ(e.kind, EstimateKind::Relocalized) << "no initial pose: the third frame is relocalized";
    }
  }
  EXPECT_GE(tracked, frames - 5) << "tracked " << tracked << ", relocalized " << relocalized;
  RecordProperty("worst_error_m", std::to_string(worst));
}

TEST(ServiceSession, AKidnappedRobotIsRelocalized) {
  const auto& log = testing::officeLog();
  ASSERT_GT(log.scans.size(), 300u);
  service::LocalizationSession session(testing::officeMap(), {});
  for (std::size_t k = 0; k < 20; ++k) {
    service::SessionFrame f;
    f.scan = log.scans[k].scan;
    f.odometry = log.scans[k].odom;
    const auto kind = session.process(f).kind;
    if (k >= 2) {
      ASSERT_NE(kind, EstimateKind::Lost) << k;
    }
  }
  // Carried 250 frames ahead: the odometry says it did not move.
  const Pose2 rebase = log.scans[19].odom * log.scans[270].odom.inverse();
  std::size_t recovered_after = 0;
  for (std::size_t k = 270; k < 280; ++k) {
    service::SessionFrame f;
    f.scan = log.scans[k].scan;
    f.odometry = rebase * log.scans[k].odom;
    const auto e = session.process(f);
    if (e.kind != EstimateKind::Lost && e.pose &&
        std::hypot(e.pose->x - log.scans[k].pose.x, e.pose->y - log.scans[k].pose.y) < 0.1) {
      recovered_after = k - 270 + 1;
      break;
    }
  }
  EXPECT_GE(recovered_after, 3u);  // the failing frame and the next start the history afresh
  EXPECT_LE(recovered_after, 5u);
}

TEST(ServiceSession, RelocalizeRequestForgetsTheTrack) {
  const auto& log = testing::officeLog();
  service::LocalizationSession session(testing::officeMap(), {});
  service::SessionFrame f;
  for (std::size_t k = 0; k < 3; ++k) {
    f.scan = log.scans[k].scan;
    f.odometry = log.scans[k].odom;
    EXPECT_EQ(session.process(f).kind, k < 2 ? EstimateKind::Lost : EstimateKind::Relocalized) << k;
  }
  f.scan = log.scans[3].scan;
  f.odometry = log.scans[3].odom;
  EXPECT_EQ(session.process(f).kind, EstimateKind::Tracked);
  // A frame without odometry is relocalized alone (its history cannot be placed).
  f.relocalize = true;
  f.odometry.reset();
  EXPECT_EQ(session.process(f).kind, EstimateKind::Relocalized);
}

TEST(ServiceSession, ScanChecksNameTheProblem) {
  laser::LaserScan s;
  laser::setCarmenFan(s, 181);
  for (auto& r : s.ranges) r = 2.0;
  EXPECT_NO_THROW(service::checkScan(s, 1000));
  auto bad = s;
  bad.ranges[7] = std::numeric_limits<double>::quiet_NaN();
  try {
    service::checkScan(bad, 1000);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("range 7"), std::string::npos) << e.what();
  }
  bad = s;
  bad.ranges[3] = -1;
  EXPECT_THROW(service::checkScan(bad, 1000), InvalidArgument);
  EXPECT_THROW(service::checkScan(s, 100), InvalidArgument);  // too many rays
  bad = s;
  bad.angle_increment = 0;
  EXPECT_THROW(service::checkScan(bad, 1000), InvalidArgument);
  bad = s;
  bad.range_max = bad.range_min;
  EXPECT_THROW(service::checkScan(bad, 1000), InvalidArgument);
  bad.ranges.clear();
  EXPECT_THROW(service::checkScan(bad, 1000), InvalidArgument);
}

TEST(ServiceMapPoints, GridWallPointsFaceTheFreeSide) {
  // A 10 x 6 room: obstacles on the border, free inside.
  OccupancyGrid g;
  g.resolution = 0.1;
  g.width = 10;
  g.height = 6;
  g.cells.assign(60, CellState::Free);
  for (long x = 0; x < 10; ++x) g.cells[x] = g.cells[50 + x] = CellState::Obstacle;
  for (long y = 0; y < 6; ++y) g.cells[y * 10] = g.cells[y * 10 + 9] = CellState::Obstacle;
  const ScanPoints p = service::wallPoints(g);
  EXPECT_EQ(p.size(), 2u * 10 + 2u * 4);  // every border cell touches the inside (corners diagonally)
  const Vec2 centre(0.5, 0.3);
  for (std::size_t k = 0; k < p.size(); ++k) EXPECT_GT(p.view[k].dot(centre - p.points[k]), 0) << k;
}

TEST(ServiceMapPoints, SegmentWallPointsAreSpacedAndSeenFromTheLeft) {
  const std::vector<Segment> segs{{Vec2(0, 0), Vec2(1, 0)}};
  const ScanPoints p = service::wallPoints(segs, 0.1);
  ASSERT_EQ(p.size(), 11u);
  EXPECT_NEAR(p.points.back().x(), 1.0, 1e-12);
  for (const Vec2& v : p.view) EXPECT_NEAR(v.y(), 1.0, 1e-12);
}

TEST(ServiceLatency, PercentilesInterpolateLikeNumpy) {
  EXPECT_DOUBLE_EQ(service::percentile({1, 2, 3, 4}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(service::percentile({5, 1, 3}, 0.0), 1);
  EXPECT_DOUBLE_EQ(service::percentile({5, 1, 3}, 1.0), 5);
  EXPECT_NEAR(service::percentile({0, 10}, 0.99), 9.9, 1e-12);
  EXPECT_TRUE(std::isnan(service::percentile({}, 0.5)));
  service::LatencyWindow w(3);
  for (double v : {100.0, 1.0, 2.0, 3.0}) w.record(v);  // 100 falls out of the window of 3
  EXPECT_EQ(w.summary().count, 3u);
  EXPECT_DOUBLE_EQ(w.summary().max_ms, 3.0);
}

}  // namespace
}  // namespace selfloc
