#include "robot/integration.h"

#include <chrono>

#include "engine/error.h"
#include "robot/odometry.h"

namespace selfloc {

void IntegrateOptions::validate() const {
  if (local_map_scans < 1) throw InvalidArgument("local_map_scans must be >= 1");
  if (!(min_measure_fraction >= 0 && min_measure_fraction <= 1))
    throw InvalidArgument("min_measure_fraction must be in [0, 1]");
  if (threads < 0) throw InvalidArgument("threads must be >= 0");
  extraction.validate();
}

IntegrationResult integrateLog(const laser::CarmenLog& log, const IntegrateOptions& options,
                               const std::function<void(std::size_t, std::size_t)>& progress) {
  options.validate();
  const auto t0 = std::chrono::steady_clock::now();
  MatcherOptions mo = options.matcher;
  mo.threads = options.threads;
  const Matcher matcher(mo);
  const ScanOdometry odom = options.use_odometry ? scanOdometry(log) : ScanOdometry{};

  IntegrationResult out;
  const std::size_t n = log.scans.size();
  out.maps.reserve(n);
  for (const auto& s : log.scans) out.maps.push_back(laser::extractPartialMap(s.scan, options.extraction));
  out.poses.assign(n, Pose2());
  out.fallback.assign(n, false);

  for (std::size_t k = 1; k < n; ++k) {
    // The local map: the last scans' segments in the frame of scan k-1, with scan k-1's free space.
    PartialMap local;
    local.free_space = out.maps[k - 1].free_space;
    const Pose2 to_prev = out.poses[k - 1].inverse();
    const std::size_t first = k > options.local_map_scans ? k - options.local_map_scans : 0;
    for (std::size_t j = k; j-- > first;) {
      const Pose2 T = to_prev * out.poses[j];
      for (const Segment& s : out.maps[j].segments) local.segments.push_back(s.transformed(T));
    }
    std::optional<Prior> prior;
    bool measured_prior = false;  // odometry, as opposed to a guess from the last motion
    Pose2 fallback_motion;  // kept when the match is poor: odometry, or no motion without it
    if (k - 1 < odom.measured.size() && odom.measured[k - 1]) {
      Prior p;
      p.T_1_2 = odom.increments[k - 1];
      p.max_translation = options.prior_max_translation;
      p.max_rotation = degToRad(options.prior_max_rotation_deg);
      prior = p;
      fallback_motion = p.T_1_2;
      measured_prior = true;
      ++out.odometry_intervals;
    }
    if (!prior && k >= 2) {
      // No odometry: the last motion (constant velocity) is the prior, with a wider gate.
      Prior p;
      p.T_1_2 = out.poses[k - 2].inverse() * out.poses[k - 1];
      p.max_translation = 2 * options.prior_max_translation;
      p.max_rotation = 2 * degToRad(options.prior_max_rotation_deg);
      prior = p;
      fallback_motion = p.T_1_2;
    }
    MatchResult r = matcher.match(local, out.maps[k], prior);
    if (!measured_prior && (!r.found || r.measure_fraction < options.min_measure_fraction)) {
      // A guessed prior's basin holds no good match: search without it (the paper's setting) before
      // giving up on this scan. (Against odometry, a prior-free match that looks good is more often
      // an alias than a correction: intel's ATE went from 2.4 m to 14 m with it.)
      const MatchResult free = matcher.match(local, out.maps[k]);
      if (free.found && free.measure_fraction > r.measure_fraction) r = free;
    }
    Pose2 motion = r.T_1_2;
    if (!r.found || r.measure_fraction < options.min_measure_fraction) {
      motion = fallback_motion;
      out.fallback[k] = true;
      ++out.fallbacks;
    }
    out.poses[k] = out.poses[k - 1] * motion;
    if (progress) progress(k + 1, n);
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace selfloc
