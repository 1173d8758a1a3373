#pragma once
// What `selfloc integrate` writes into its output folder: trajectory.tum (TUM), map.yaml + map.pgm
// (ROS map_server), map.png (the grid with the trajectory), segments.svg and report.json. Each file is
// written to a temporary name and renamed.
#include <optional>
#include <string>

#include "engine/vote_grid.h"
#include "robot/integration.h"
#include "robot/trajectory.h"

namespace selfloc {

// The vote grid of section 2.3 built from every scan's free space at the given world poses.
VoteGrid buildVoteGrid(const std::vector<PartialMap>& maps, const std::vector<Pose2>& poses,
                       const VoteGridOptions& options = {});

struct IntegrationReport {
  std::string dataset;
  std::size_t scans = 0;
  double seconds = 0.0;
  std::size_t fallbacks = 0;
  bool odometry = false;
  bool loop_closure = false;
  std::size_t loops = 0;
  std::optional<AlignedErrors> errors;  // when the log has reference poses (P3)
  // Free-cell IoU of the grid at the (ATE-aligned) estimated poses against the grid at the
  // reference poses, when the log has them.
  std::optional<double> map_free_iou;
};

IntegrationReport reportOf(const laser::CarmenLog& log, const IntegrationResult& result,
                           bool odometry, bool has_reference);
std::string reportJson(const IntegrationReport& report);

// Writes every output into `dir` (created if missing); returns the path of map.png.
std::string writeIntegrationOutputs(const laser::CarmenLog& log, const IntegrationResult& result,
                                    const IntegrationReport& report, const std::string& dir);

}  // namespace selfloc
