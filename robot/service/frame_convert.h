#pragma once
// Between the wire messages of robot/service/selfloc.proto and the session's types.
#include <string>

#include "robot/service/localization_session.h"
#include "robot/service/selfloc.pb.h"
#include "sensors/laser/carmen_log.h"

namespace selfloc::service {

// The map a server serves, and the names a frame may give it by (Frame.map).
struct MapName {
  std::string name;  // e.g. "intel" (ServerOptions: --name, default the file's stem)
  std::string path;  // as given to --map
  bool accepts(const std::string& requested) const {
    return requested.empty() || requested == name || requested == path;
  }
};

// The frame as a session frame. Throws InvalidArgument with a message for the client: an unknown
// map, no observation, an observation kind this server does not localize with, a ray_count that
// does not match the ranges, a bad scan (checkScan), non-finite odometry.
SessionFrame fromProto(const v1::Frame& frame, const MapName& map, std::size_t max_rays);

void toProto(const SessionEstimate& estimate, v1::Estimate* out);

// A log scan as a frame (CARMEN fan explicit, odometry from the FLASER line).
v1::Frame toProto(const laser::LogScan& scan, std::uint64_t sequence);

Pose2 fromProto(const v1::Pose2& p);
void toProto(const Pose2& p, v1::Pose2* out);

}  // namespace selfloc::service
