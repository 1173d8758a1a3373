#pragma once
// The map a localization server serves: loaded once, read-only, shared by every session. It holds
// the map's wall segments with the voting localizer over them (global relocalization, paper section
// 2.4) and the map's wall points with their lines (tracking, engine/point_map.h).
#include <memory>
#include <string>
#include <vector>

#include "engine/grid/occupancy_grid.h"
#include "engine/points/point_map.h"
#include "engine/geometry/segment.h"
#include "engine/localization/voting_localizer.h"
#include "robot/service/service_options.h"

namespace selfloc::service {

// The wall surface of a grid as points a laser would return: the centre of every Obstacle cell with
// a Free cell among its 8 neighbours, seen from the mean direction of those Free cells. The cell
// holding a return is the obstacle, so its centre is the unbiased guess of where the wall is.
ScanPoints wallPoints(const OccupancyGrid& grid);

// Points every `step` metres along each directed segment (both ends included), seen from the left.
ScanPoints wallPoints(const std::vector<Segment>& segments, double step);

struct ServiceMap {
  std::string path;
  std::vector<Segment> segments;  // world frame, seen side on the left
  std::size_t wall_points = 0;    // points given to the point map (before voxel averaging)
  std::unique_ptr<const PointMap> points;
  std::unique_ptr<const VotingLocalizer> localizer;
  double load_seconds = 0.0;
};

// A map_server YAML (by its extension .yaml / .yml) or a selfloc segment map. Throws ParseError /
// IoError for a file that cannot be read, InvalidArgument for a map with no wall to localize on.
std::shared_ptr<const ServiceMap> loadServiceMap(const std::string& path, const ServiceMapOptions& options);

// The same from segments already in memory (tests, other tools); `path` only names it.
std::shared_ptr<const ServiceMap> serviceMapFromSegments(std::vector<Segment> segments, const std::string& path,
                                                         const ServiceMapOptions& options);

}  // namespace selfloc::service
