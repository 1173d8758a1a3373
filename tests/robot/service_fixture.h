#pragma once
// Shared by the service tests: the simulated office log (data/office.log, `selfloc simulate` of
// data/office.plan), its map built from the log's reference poses (a vote grid written as a
// map_server YAML and read back, the path `selfloc serve --map` takes), and an in-process server on a
// free loopback port.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <string>

#include "robot/protocols/integration_outputs.h"
#include "robot/io/map_io.h"
#include "robot/service/localization_server.h"
#include "robot/service/service_map.h"
#include "sensors/laser/carmen_log.h"
#include "sensors/laser/segment_extraction.h"

namespace selfloc::testing {

inline const laser::CarmenLog& officeLog() {
  static const laser::CarmenLog log = laser::readCarmenLog(std::string(SELFLOC_DATA_DIR) + "/office.log");
  return log;
}

// The office map in the log's frame (built from the reference poses), loaded as the server loads it.
inline std::shared_ptr<const service::ServiceMap> officeMap() {
  static const std::shared_ptr<const service::ServiceMap> map = [] {
    const laser::CarmenLog& log = officeLog();
    std::vector<PartialMap> maps;
    std::vector<Pose2> poses;
    for (const auto& s : log.scans) {
      maps.push_back(laser::extractPartialMap(s.scan));
      poses.push_back(s.pose);
    }
    const auto dir = std::filesystem::temp_directory_path() / ("selfloc_service_map_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    writeMapServer(buildVoteGrid(maps, poses), (dir / "office.yaml").string(), "office.pgm");
    service::ServiceMapOptions o;
    o.localizer.threads = 1;
    auto m = service::loadServiceMap((dir / "office.yaml").string(), o);
    std::filesystem::remove_all(dir);
    return m;
  }();
  return map;
}

inline service::ServerOptions loopbackOptions(int threads = 2) {
  service::ServerOptions o;
  o.listen = "127.0.0.1:0";
  o.threads = threads;
  o.shutdown_grace_s = 2.0;
  o.relocalize_async = false;  // frame-exact expectations; ServiceServer.BackgroundRelocalization tests the other
  return o;
}

}  // namespace selfloc::testing
