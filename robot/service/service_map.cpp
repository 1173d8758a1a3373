#include "robot/service/service_map.h"

#include <chrono>
#include <cmath>

#include "engine/error.h"
#include "robot/io/map_io.h"
#include "robot/io/segment_map_io.h"

namespace selfloc::service {

void ServiceMapOptions::validate() const {
  if (!(segment_point_step_m > 0 && std::isfinite(segment_point_step_m)))
    throw InvalidArgument("map segment_point_step_m must be > 0");
  point_map.validate();
  vectorize.validate();
  localizer.validate();
}

ScanPoints wallPoints(const OccupancyGrid& grid) {
  ScanPoints out;
  for (long y = 0; y < grid.height; ++y)
    for (long x = 0; x < grid.width; ++x) {
      if (grid.at(x, y) != CellState::Obstacle) continue;
      Vec2 view = Vec2::Zero();
      for (long dy = -1; dy <= 1; ++dy)
        for (long dx = -1; dx <= 1; ++dx)
          if ((dx || dy) && grid.at(x + dx, y + dy) == CellState::Free)
            view += Vec2(static_cast<double>(dx), static_cast<double>(dy)).normalized();
      if (view.norm() < 1e-9) continue;  // inside a wall, or free on opposite sides equally
      out.points.push_back(grid.cellCenter(x, y));
      out.view.push_back(view.normalized());
    }
  return out;
}

ScanPoints wallPoints(const std::vector<Segment>& segments, double step) {
  if (!(step > 0)) throw InvalidArgument("wallPoints: step must be > 0");
  ScanPoints out;
  for (const Segment& s : segments) {
    const Vec2 d = s.b - s.a;
    const double len = d.norm();
    if (!(len > 0)) continue;
    const Vec2 left(-d.y() / len, d.x() / len);
    const auto n = static_cast<std::size_t>(std::ceil(len / step));
    for (std::size_t k = 0; k <= n; ++k) {
      out.points.push_back(s.a + d * (static_cast<double>(k) / static_cast<double>(n)));
      out.view.push_back(left);
    }
  }
  return out;
}

namespace {

bool isYaml(const std::string& path) {
  auto ends = [&](const std::string& e) {
    return path.size() >= e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0;
  };
  return ends(".yaml") || ends(".yml");
}

std::shared_ptr<const ServiceMap> build(std::vector<Segment> segments, ScanPoints points, const std::string& path,
                                        const ServiceMapOptions& options,
                                        std::chrono::steady_clock::time_point t0) {
  if (segments.empty()) throw InvalidArgument(path + ": the map has no wall segment to localize on");
  if (points.size() == 0) points = wallPoints(segments, options.segment_point_step_m);
  auto map = std::make_shared<ServiceMap>();
  map->path = path;
  map->wall_points = points.size();
  map->points = std::make_unique<const PointMap>(std::vector<ScanPoints>{std::move(points)}, options.point_map);
  map->localizer = std::make_unique<const VotingLocalizer>(segments, options.localizer);
  map->segments = std::move(segments);
  map->load_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return map;
}

}  // namespace

std::shared_ptr<const ServiceMap> loadServiceMap(const std::string& path, const ServiceMapOptions& options) {
  options.validate();
  const auto t0 = std::chrono::steady_clock::now();
  if (isYaml(path)) {
    const OccupancyGrid grid = readMapServer(path);
    std::vector<Segment> segments = vectorizeGrid(grid, options.vectorize);
    return build(std::move(segments), wallPoints(grid), path, options, t0);
  }
  return build(readSegmentMap(path), ScanPoints{}, path, options, t0);
}

std::shared_ptr<const ServiceMap> serviceMapFromSegments(std::vector<Segment> segments, const std::string& path,
                                                         const ServiceMapOptions& options) {
  options.validate();
  return build(std::move(segments), ScanPoints{}, path, options, std::chrono::steady_clock::now());
}

}  // namespace selfloc::service
