#include "robot/protocols/integrate_log.h"

#include <chrono>

#include "sensors/laser/odometry.h"

namespace selfloc {

IntegrationResult integrateLog(const laser::CarmenLog& log, const IntegrateOptions& options,
                               const std::function<void(std::size_t, std::size_t)>& progress,
                               const laser::SegmentExtractionOptions& extraction,
                               const LoopProgress& loop_progress) {
  options.validate();
  extraction.validate();
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<PartialMap> maps;
  maps.reserve(log.scans.size());
  for (const auto& s : log.scans) maps.push_back(laser::extractPartialMap(s.scan, extraction));
  const double extraction_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  IntegrationResult r = integrate(std::move(maps), options.use_odometry ? scanOdometry(log) : ScanOdometry{},
                                  options, progress, loop_progress);
  r.seconds += extraction_s;  // the segment extraction is part of the integration's time, as in P1
  return r;
}

}  // namespace selfloc
