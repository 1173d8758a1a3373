#pragma once
// The CARMEN adapter of batch integration (P3): a log's scans become partial maps (sensors/laser), its
// ODOM lines odometry increments, and engine/mapping/integrator.h does the rest.
#include <cstddef>
#include <functional>

#include "engine/mapping/integrator.h"
#include "sensors/laser/carmen_log.h"
#include "sensors/laser/segment_extraction.h"

namespace selfloc {

IntegrationResult integrateLog(const laser::CarmenLog& log, const IntegrateOptions& options,
                               const std::function<void(std::size_t, std::size_t)>& progress = {},
                               const laser::SegmentExtractionOptions& extraction = {},
                               const LoopProgress& loop_progress = {});

}  // namespace selfloc
