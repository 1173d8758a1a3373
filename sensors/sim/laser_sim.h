#pragma once
// Simulated laser logs: a robot driving a floor plan's waypoints, scanning with a 180 degree fan, with
// odometry that drifts. Written as a CARMEN log whose FLASER poses are the reference (true) poses, as in
// the "corrected" Radish logs, so the same tools score simulated and real runs.
#include <cstdint>
#include <string>
#include <vector>

#include "sensors/laser/carmen_log.h"
#include "sensors/sim/floor_plan.h"

namespace selfloc::sim {

struct LaserSimOptions {
  std::size_t rays = 361;            // over 180 degrees: 0.5 degree rays, as in the paper
  double max_range = 40.0;           // metres; rays that hit nothing read max_range + 10 (a sentinel)
  double range_noise = 0.01;         // metres, std dev of Gaussian range noise
  double speed = 0.5;                // m/s along the route
  double scan_spacing = 0.25;        // metres driven between scans
  double odom_trans_noise = 0.02;    // fraction of distance driven (std dev)
  double odom_rot_noise = 0.02;      // radians of heading noise per radian turned (std dev)
  std::uint32_t seed = 1;
  // Additions (defaults chosen so a 90 m route drifts visibly but a matcher can still close the loop):
  double odom_heading_drift = 0.001;  // radians of heading the odometry gains per metre driven (a bias,
                                      // as from unequal wheel radii; the sign is that of the value)
  double turn_rate = 0.5;             // rad/s when turning in place at a waypoint (for the stamps)
  double turn_scan_step_deg = 15.0;   // a scan every this many degrees turned in place
  // Door states per pass of the route: pass k uses closed_doors_per_pass[k % size] (empty: all open).
  // The route is driven `passes` times, so doors can change state between passes.
  int passes = 1;
  std::vector<std::vector<std::string>> closed_doors_per_pass;
};

// Casts one scan from `pose` (robot frame = laser frame, no offset) against `obstacles`: the nearest exact
// ray / segment intersection per ray plus N(0, range_noise) (std::mt19937 seeded by noise_seed, one draw
// per ray in ray order, none when range_noise == 0); rays that hit nothing within max_range read
// max_range + 10. The fan is setCarmenFan(scan, rays); range_min 0.05, range_max max_range; stamp 0.
laser::LaserScan castScan(const std::vector<Segment>& obstacles, const Pose2& pose,
                          const LaserSimOptions& options, std::uint32_t noise_seed);

// Drives the route and returns the log (scans with reference and odometry poses, ODOM lines).
// The robot starts at waypoint 0 facing waypoint 1, drives each leg straight and turns in place at the
// waypoints; between passes it drives from the last waypoint back to the first (nothing to drive when the
// route already ends at its start). Scans: one at the start, one every scan_spacing metres (the count
// runs on across waypoints where the robot does not turn), one on arrival at a waypoint where it turns,
// one every ~turn_scan_step_deg while turning in place (the last at the end of the turn, after which the
// distance count restarts), and one at the end. So each increment between scans is a pure drive of at
// most scan_spacing or a pure turn of at most turn_scan_step_deg.
// Odometry starts at the true start pose and integrates each true increment between scans with noise
// drawn from std::mt19937(seed): a drive of d reads d * (1 + odom_trans_noise * N) and turns the heading by
// odom_heading_drift * d; a turn of a reads a + odom_rot_noise * |a| * N. Scan k's range noise is seeded
// from (seed, k), so it does not depend on the odometry draws. There is exactly one ODOM entry per
// scan, in the same order (what writeCarmenLog pairs), stamped 5 ms before its scan; line numbers are 0.
// Raises InvalidArgument for options outside their domain (rays < 2, non-positive max_range, speed,
// scan_spacing, turn_rate or turn step, negative noise, passes < 1), a route of fewer than two distinct
// waypoints, an unknown door name, or a route leg that crosses an obstacle in its pass (a wall, a box, or
// a door closed in that pass: the robot cannot drive through it).
laser::CarmenLog simulateLog(const FloorPlan& plan, const LaserSimOptions& options);

}  // namespace selfloc::sim
