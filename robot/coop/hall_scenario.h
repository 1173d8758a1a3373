#pragma once
// A simulated hall like the paper's Figure 13: n robots with circular bodies wander a rectangular hall
// with pillars (the mapped landmarks); each reads its odometry every step and now and then measures a
// pillar or another robot (laser range to its body, bearing, relative pose). The whole world follows from
// the options and the seed, so every robot process of `coop robot` builds the same one and reads only its
// own sensors from it.
#include <cstdint>
#include <string>
#include <vector>

#include "engine/cooperative/centralized_filter.h"
#include "engine/cooperative/distributed_filter.h"
#include "engine/cooperative/measurements.h"
#include "engine/geometry/segment.h"

namespace selfloc::coop {

struct HallOptions {
  int robots = 4;
  int steps = 100;
  std::uint32_t seed = 1;
  double width_m = 20.0, height_m = 12.0;  // the hall
  double body_radius_m = 0.3;              // each robot's circular body (the laser's target)
  double speed_m = 0.2;                    // metres driven per step
  double measure_probability = 0.3;        // a robot measures something in a step with this probability
  double max_range_m = 8.0;                // sensing range for robots and pillars
  // Noise (std devs): odometry per metre driven and per radian turned, plus a floor each step.
  double odom_trans_noise = 0.05, odom_rot_noise = 0.05, odom_floor = 0.002;
  double range_sigma_m = 0.02, bearing_sigma_rad = 0.02, relative_sigma_m = 0.05, relative_sigma_rad = 0.02;
  double landmark_range_sigma_m = 0.05, landmark_bearing_sigma_rad = 0.03;
  double initial_sigma_m = 0.3, initial_sigma_rad = 0.05;  // error of the initial estimates
  // Measurement kinds drawn (robot-to-robot ones need another robot within range).
  bool landmarks = true, ranges = true, bearings = true, relative_poses = true;
  void validate() const;  // InvalidArgument naming the option
};

struct HallStep {
  std::vector<Odometry> odometry;         // per robot (step 0: zero motion)
  std::vector<Measurement> measurements;  // ordered by measuring robot, then by draw
};

struct HallScenario {
  HallOptions options;
  std::vector<Segment> walls;
  std::vector<Vec2> landmarks;
  std::vector<PoseVec> initial_estimate;
  std::vector<Mat3> initial_covariance;
  std::vector<std::vector<PoseVec>> truth;  // [step][robot], after the step's motion
  std::vector<HallStep> steps;
};

HallScenario makeHallScenario(const HallOptions& options);

// Runs a scenario through the centralized filter (eq. 21). A measurement the filter rejects at its
// estimate (a ray that misses the estimated body) is skipped and counted, as the measuring robot of the
// distributed form skips it. estimates[step][robot] when `track` is given.
struct CentralizedRun {
  int applied = 0, skipped = 0;
  double us_per_update = 0.0;
  std::vector<std::vector<PoseVec>> estimates;
};
CentralizedRun runCentralized(const HallScenario& s, CentralizedFilter& filter);

// The same scenario through the distributed fleet (the messages passed in one process).
struct DistributedRun {
  int applied = 0, skipped = 0;
  double us_per_update_per_robot = 0.0;  // one update's time over all robots / n
  std::vector<std::vector<PoseVec>> estimates;
};
DistributedRun runDistributed(const HallScenario& s, DistributedFleet& fleet);

// The largest difference between the two filters over every element of the joint state and covariance,
// relative to the element's natural scale: sqrt(L_aa L_bb) for L_ab (its Cauchy-Schwarz bound),
// max(|x_a|, sqrt(L_aa)) for x_a (angles wrapped).
double maxRelativeDifference(const Eigen::VectorXd& x, const Eigen::MatrixXd& L, const Eigen::VectorXd& x_ref,
                             const Eigen::MatrixXd& L_ref);

}  // namespace selfloc::coop
