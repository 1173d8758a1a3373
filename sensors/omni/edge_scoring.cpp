#include "sensors/omni/edge_scoring.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include "engine/geometry/pose2.h"

namespace selfloc::omni {
namespace {

double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

void EdgeScore::add(const EdgeScore& o) {
  reported += o.reported;
  matched += o.matched;
  eligible += o.eligible;
  eligible_found += o.eligible_found;
  azimuth_errors_deg.insert(azimuth_errors_deg.end(), o.azimuth_errors_deg.begin(), o.azimuth_errors_deg.end());
  distance_rel_errors.insert(distance_rel_errors.end(), o.distance_rel_errors.begin(), o.distance_rel_errors.end());
  eligible_distance_rel_errors.insert(eligible_distance_rel_errors.end(), o.eligible_distance_rel_errors.begin(),
                                      o.eligible_distance_rel_errors.end());
}

double EdgeScore::medianAzimuthErrorDeg() const { return median(azimuth_errors_deg); }
double EdgeScore::medianDistanceRelError() const { return median(distance_rel_errors); }
double EdgeScore::medianEligibleDistanceRelError() const { return median(eligible_distance_rel_errors); }

EdgeScore scoreEdges(const std::vector<RadialEdge>& reported, const std::vector<sim::OmniEdgeTruth>& truth) {
  EdgeScore s;
  s.reported = static_cast<int>(reported.size());
  const auto eligible = sim::eligibleEdges(truth);
  for (bool e : eligible) s.eligible += e;
  std::vector<std::tuple<double, int, int>> pairs;  // (|azimuth difference|, reported, truth)
  for (int i = 0; i < static_cast<int>(reported.size()); ++i)
    for (int j = 0; j < static_cast<int>(truth.size()); ++j) {
      const double d = std::abs(wrapAngle(reported[i].azimuth_rad - truth[j].azimuth_rad));
      if (d <= degToRad(1.5)) pairs.emplace_back(d, i, j);
    }
  std::sort(pairs.begin(), pairs.end());
  std::vector<bool> used_r(reported.size(), false), used_t(truth.size(), false);
  for (const auto& [d, i, j] : pairs) {
    if (used_r[i] || used_t[j]) continue;
    used_r[i] = used_t[j] = true;
    ++s.matched;
    s.matches.push_back({i, j, d});
    if (eligible[j]) {
      ++s.eligible_found;
      s.azimuth_errors_deg.push_back(radToDeg(d));
    }
    if (truth[j].contact_imaged && truth[j].distance_m <= 2.0) {
      const auto& D = reported[i].distance_m;
      const double err = D ? std::abs(*D - truth[j].distance_m) / truth[j].distance_m
                           : std::numeric_limits<double>::infinity();
      s.distance_rel_errors.push_back(err);
      if (eligible[j]) s.eligible_distance_rel_errors.push_back(err);
    }
  }
  return s;
}

}  // namespace selfloc::omni
