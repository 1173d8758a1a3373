#include "robot/service/frame_convert.h"

#include <cmath>

#include "engine/error.h"

namespace selfloc::service {

Pose2 fromProto(const v1::Pose2& p) { return Pose2(p.x(), p.y(), p.theta()); }

void toProto(const Pose2& p, v1::Pose2* out) {
  out->set_x(p.x);
  out->set_y(p.y);
  out->set_theta(p.theta);
}

SessionFrame fromProto(const v1::Frame& f, const MapName& map, std::size_t max_rays) {
  if (!map.accepts(f.map()))
    throw InvalidArgument("unknown map '" + f.map() + "': this server serves '" + map.name + "' (" + map.path + ")");
  switch (f.observation_case()) {
    case v1::Frame::kScan: break;
    case v1::Frame::kFloorCamera:
      throw InvalidArgument("floor_camera observations are not localized by this server (send a scan)");
    case v1::Frame::kOmni:
      throw InvalidArgument("omni observations are not localized by this server (send a scan)");
    default: throw InvalidArgument("frame has no observation: a scan is needed");
  }
  const v1::LaserScan& s = f.scan();
  if (s.ray_count() > 0 && s.ray_count() != static_cast<std::uint32_t>(s.ranges_size()))
    throw InvalidArgument("wrong ray count: ray_count is " + std::to_string(s.ray_count()) + " but ranges holds " +
                          std::to_string(s.ranges_size()) + " values");
  if (static_cast<std::size_t>(s.ranges_size()) > max_rays)
    throw InvalidArgument("scan has " + std::to_string(s.ranges_size()) + " rays, more than the server's limit of " +
                          std::to_string(max_rays));
  SessionFrame out;
  laser::LaserScan& scan = out.scan;
  scan.ranges.assign(s.ranges().begin(), s.ranges().end());
  if (s.angle_min() == 0 && s.angle_increment() == 0) {
    if (scan.ranges.size() < 2) throw InvalidArgument("scan has fewer than 2 rays");
    laser::setCarmenFan(scan, scan.ranges.size());
  } else {
    scan.angle_min = s.angle_min();
    scan.angle_increment = s.angle_increment();
  }
  if (s.range_min() != 0) scan.range_min = s.range_min();
  if (s.range_max() != 0) scan.range_max = s.range_max();
  if (s.has_laser_offset()) scan.laser_offset = fromProto(s.laser_offset());
  scan.stamp = f.stamp();
  checkScan(scan, max_rays);
  if (f.has_odometry()) {
    const auto& o = f.odometry();
    if (!std::isfinite(o.x()) || !std::isfinite(o.y()) || !std::isfinite(o.theta()))
      throw InvalidArgument("odometry pose must be finite");
    out.odometry = fromProto(o);
  }
  out.relocalize = f.relocalize();
  return out;
}

void toProto(const SessionEstimate& e, v1::Estimate* out) {
  switch (e.kind) {
    case EstimateKind::Tracked: out->set_kind(v1::TRACKED); break;
    case EstimateKind::Relocalized: out->set_kind(v1::RELOCALIZED); break;
    case EstimateKind::Lost: out->set_kind(v1::LOST); break;
  }
  if (e.pose) toProto(*e.pose, out->mutable_pose());
  if (e.covariance)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) out->add_covariance((*e.covariance)(r, c));
  out->set_confidence(e.confidence);
  out->set_inlier_fraction(e.inlier_fraction);
}

v1::Frame toProto(const laser::LogScan& s, std::uint64_t sequence) {
  v1::Frame f;
  f.set_stamp(s.stamp);
  f.set_sequence(sequence);
  toProto(s.odom, f.mutable_odometry());
  v1::LaserScan* scan = f.mutable_scan();
  scan->set_angle_min(s.scan.angle_min);
  scan->set_angle_increment(s.scan.angle_increment);
  scan->set_range_min(s.scan.range_min);
  scan->set_range_max(s.scan.range_max);
  scan->set_ray_count(static_cast<std::uint32_t>(s.scan.ranges.size()));
  for (double r : s.scan.ranges) scan->add_ranges(static_cast<float>(r));
  toProto(s.scan.laser_offset, scan->mutable_laser_offset());
  return f;
}

}  // namespace selfloc::service
