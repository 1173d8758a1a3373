#pragma once
// One robot of the distributed filter as its own process, talking to the others over Eclipse Cyclone
// DDS (topic "selfloc_coop", reliable, keep-all, transient-local): `selfloc coop robot`.
//
// Protocol, in rounds (one per step of the hall scenario, which every process builds from the same
// options and seed; each robot reads only its own odometry and its own measurements from it):
//   1. every robot predicts with its own odometry (local, O(1)) and publishes its state (x_k, Sigma_kk,
//      Phi_k); all wait for the n states of the round;
//   2. turns in robot order: robot t publishes the broadcast terms of each of its measurements in turn
//      (skipping one whose model is undefined at its estimate), then an end of turn; every robot answers
//      each broadcast with its column term, and when the n columns are in, updates itself (eqs. 23-25)
//      and its copy of the others' states.
// Every message carries the writer's sequence number; a gap is reported as a lost message and ends the
// run with an error (never a silent divergence). Waiting longer than the timeout for any message is an
// error naming what was awaited.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "engine/cooperative/distributed_filter.h"
#include "robot/coop/hall_scenario.h"

namespace selfloc::coop {

// The configuration the project ships (robot/coop/cyclonedds.xml): loopback, no multicast.
const std::string& defaultDdsConfig();

struct CoopRobotOptions {
  int id = 0;
  HallOptions hall;              // robots, steps, seed: the same in every process
  int domain = 0;                // DDS domain id, 0..200 (one per run keeps runs apart)
  std::string dds_config;        // Cyclone XML; empty: defaultDdsConfig()
  double timeout_s = 30.0;       // the longest wait for any message (and for discovery)
  DistributedFilterOptions filter;
  std::uint64_t drop_seq = 0;    // fault injection for tests: this robot never sends its message with
                                 // this sequence number (0: none)
  void validate() const;         // InvalidArgument naming the option
};

struct CoopRobotResult {
  RobotState state;                   // this robot's final pose, covariance and factor
  std::vector<Mat3> cross_covariance; // Sigma_kl, l = 0..n-1 (l == k: Sigma_kk), in true coordinates
  int applied = 0, skipped = 0;       // measurements of all robots applied; this robot's skipped
  std::uint64_t sent = 0, received = 0;
  double update_us = 0.0;             // mean time of this robot's column + update per measurement
  double seconds = 0.0;               // wall time, discovery included
};

// Runs robot `id` to the end of the scenario. `progress` (may be empty) gets one line per round.
// Throws IoError for DDS failures, timeouts and lost messages, InvalidArgument for bad options.
CoopRobotResult runCoopRobot(const CoopRobotOptions& options,
                             const std::function<void(const std::string&)>& progress = {});

}  // namespace selfloc::coop
