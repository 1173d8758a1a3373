#include "sensors/sim/omni_drive.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "engine/error.h"

namespace selfloc::sim {

void OmniDriveOptions::validate() const {
  if (frames < 2 || frames > 100000) throw InvalidArgument("drive frames must lie in [2, 100000]");
  if (!(frame_period_s > 0.0)) throw InvalidArgument("drive frame_period_s must be > 0");
  if (!(heading_baseline_m > 0.0)) throw InvalidArgument("drive heading_baseline_m must be > 0");
  if (!(std::abs(odometry_scale_error) < 0.5)) throw InvalidArgument("drive odometry_scale_error must lie in (-0.5, 0.5)");
  if (!std::isfinite(odometry_yaw_drift_rad_per_m)) throw InvalidArgument("drive odometry_yaw_drift_rad_per_m must be finite");
  if (!(odometry_noise_m >= 0.0)) throw InvalidArgument("drive odometry_noise_m must be >= 0");
  if (!(odometry_noise_rad >= 0.0)) throw InvalidArgument("drive odometry_noise_rad must be >= 0");
  if (carried_at < 0 || carried_at >= frames) throw InvalidArgument("drive carried_at must lie in [0, frames)");
  if (carried_frames < 1 || carried_frames > 100000) throw InvalidArgument("drive carried_frames must lie in [1, 100000]");
}

OmniDrive planOmniDrive(const OmniPlan& plan, const OmniDriveOptions& opt) {
  opt.validate();
  const auto& w = plan.waypoints;
  if (w.size() < 2) throw InvalidArgument("a drive needs a plan with at least two waypoints");
  std::vector<double> cum{0.0};
  for (std::size_t i = 1; i < w.size(); ++i) cum.push_back(cum.back() + (w[i] - w[i - 1]).norm());
  const double length = cum.back();
  if (!(length > 0.0)) throw InvalidArgument("the plan's waypoints do not span any distance");
  auto at = [&](double s) {
    s = std::clamp(s, 0.0, length);
    std::size_t i = 1;
    while (i + 1 < cum.size() && cum[i] < s) ++i;
    const double seg = cum[i] - cum[i - 1];
    const double f = seg > 0.0 ? (s - cum[i - 1]) / seg : 0.0;
    return Vec2(w[i - 1] + f * (w[i] - w[i - 1]));
  };
  OmniDrive d;
  const int skipped = opt.carried_at > 0 ? opt.carried_frames : 0;
  for (int k = 0; k < opt.frames; ++k) {
    const int along = opt.carried_at > 0 && k >= opt.carried_at ? k + skipped : k;
    const double s = length * along / (opt.frames + skipped - 1);
    const Vec2 p = at(s);
    const double b = 0.5 * opt.heading_baseline_m;
    const Vec2 dir = at(s + b) - at(s - b);
    d.truth.emplace_back(p.x(), p.y(), std::atan2(dir.y(), dir.x()));
    d.t_s.push_back(k * opt.frame_period_s);
  }
  std::mt19937_64 rng(opt.seed);
  std::normal_distribution<double> nm(0.0, opt.odometry_noise_m), nr(0.0, opt.odometry_noise_rad);
  d.odometry.emplace_back(0.0, 0.0, 0.0);
  for (int k = 1; k < opt.frames; ++k) {
    if (k == opt.carried_at) {  // carried: the wheels do not turn
      d.odometry.push_back(d.odometry.back());
      continue;
    }
    const Pose2 inc = d.truth[k - 1].inverse() * d.truth[k];
    const double dist = inc.translation().norm();
    // The draws in a fixed order (heading, y, x: GCC's order of the constructor's arguments, which the
    // language leaves unspecified; clang's differed, so the same seed gave another drive).
    const double n_theta = opt.odometry_noise_rad > 0 ? nr(rng) : 0.0;
    const double n_y = opt.odometry_noise_m > 0 ? nm(rng) : 0.0;
    const double n_x = opt.odometry_noise_m > 0 ? nm(rng) : 0.0;
    const Pose2 noisy((1.0 + opt.odometry_scale_error) * inc.x + n_x, (1.0 + opt.odometry_scale_error) * inc.y + n_y,
                      inc.theta + opt.odometry_yaw_drift_rad_per_m * dist + n_theta);
    d.odometry.push_back(d.odometry.back() * noisy);
  }
  return d;
}

}  // namespace selfloc::sim
