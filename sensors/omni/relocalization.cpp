#include "sensors/omni/relocalization.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>

#include "engine/error.h"
#include "engine/localization/pose_ekf.h"

namespace selfloc::omni {

void RelocalizationOptions::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw InvalidArgument(std::string("RelocalizationOptions.") + name + " must be finite and > 0, got " +
                            std::to_string(v));
  };
  auto nonneg = [](double v, const char* name) {
    if (!(v >= 0.0) || !std::isfinite(v))
      throw InvalidArgument(std::string("RelocalizationOptions.") + name + " must be finite and >= 0, got " +
                            std::to_string(v));
  };
  positive(bearing_sigma_rad, "bearing_sigma_rad");
  positive(distance_sigma_floor_m, "distance_sigma_floor_m");
  nonneg(distance_sigma_rel, "distance_sigma_rel");
  nonneg(distance_sigma_quad_per_m, "distance_sigma_quad_per_m");
  positive(gate_sigmas, "gate_sigmas");
  nonneg(ambiguity_margin, "ambiguity_margin");
  positive(min_pair_separation_m, "min_pair_separation_m");
  nonneg(min_range_m, "min_range_m");
  positive(max_range_m, "max_range_m");
  nonneg(min_score_margin, "min_score_margin");
  positive(distinct_position_m, "distinct_position_m");
  positive(distinct_heading_rad, "distinct_heading_rad");
  if (!(min_inlier_share >= 0.0 && min_inlier_share <= 1.0))
    throw InvalidArgument("RelocalizationOptions.min_inlier_share must lie in [0, 1]");
  if (min_inliers < 3) throw InvalidArgument("RelocalizationOptions.min_inliers must be >= 3");
  if (min_distance_inliers < 2) throw InvalidArgument("RelocalizationOptions.min_distance_inliers must be >= 2");
  if (refine_best < 1) throw InvalidArgument("RelocalizationOptions.refine_best must be >= 1");
}

namespace {

struct Obs {
  double az = 0.0;
  std::optional<double> d;
  double sd = 0.0;  // sigma of d
  Vec2 p = Vec2::Zero();  // the point in the robot frame (with a distance only)
};

struct Match {
  int obs = -1, landmark = -1;
  bool with_distance = false;
  bool ambiguous = false;  // another map edge fits the detection nearly as well (not used to refine)
};

struct Scored {
  Pose2 pose;
  double score = 0.0;
  double cost = 0.0;  // the matches' normalized squared distances: the better fit among equal scores
  int inliers = 0, distance_inliers = 0;
  std::vector<Match> matches;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Identity();
};

// The detections a pose explains. `sigma_xy` and `sigma_theta` widen the gates by the pose's own
// uncertainty: a detection matches the map edge whose bearing (and distance, where measured) lies within
// the gate, nearest in normalized distance. A detection with a distance explains nothing unless the
// distance matches too (it counts 2, a bearing alone 1).
Scored scorePose(const Pose2& X, const std::vector<Obs>& obs, const std::vector<Vec2>& landmarks,
                 const RelocalizationOptions& o, double sigma_xy, double sigma_theta) {
  Scored s;
  s.pose = X;
  s.cov = Eigen::Vector3d(sigma_xy * sigma_xy, sigma_xy * sigma_xy, sigma_theta * sigma_theta).asDiagonal();
  struct Pred {
    double bearing, range;
    int l;
  };
  std::vector<Pred> pred;
  pred.reserve(landmarks.size());
  const PoseApplier inv(X.inverse());
  for (std::size_t l = 0; l < landmarks.size(); ++l) {
    const Vec2 q = inv(landmarks[l]);
    const double r = q.norm();
    if (r < o.min_range_m || r > o.max_range_m) continue;
    pred.push_back({std::atan2(q.y(), q.x()), r, static_cast<int>(l)});
  }
  const double g2 = o.gate_sigmas * o.gate_sigmas;
  // Every gated (detection, map edge) pair, then one to one, nearest first: a map edge explains one
  // detection at most.
  struct Cand {
    double cost;
    int k, l;
  };
  std::vector<Cand> cand;
  std::vector<double> best_cost(obs.size(), g2 + 1.0), second_cost(obs.size(), g2 + 1.0);
  for (std::size_t k = 0; k < obs.size(); ++k) {
    const Obs& z = obs[k];
    for (const Pred& p : pred) {
      const double sb2 = o.bearing_sigma_rad * o.bearing_sigma_rad + sigma_theta * sigma_theta +
                         (sigma_xy / p.range) * (sigma_xy / p.range);
      const double db = wrapAngle(z.az - p.bearing);
      double c = db * db / sb2;
      if (c > g2) continue;
      if (z.d) {
        const double dr = *z.d - p.range;
        const double cr = dr * dr / (z.sd * z.sd + sigma_xy * sigma_xy);
        if (cr > g2) continue;
        c += cr;
      }
      cand.push_back({c, static_cast<int>(k), p.l});
      if (c < best_cost[k]) {
        second_cost[k] = best_cost[k];
        best_cost[k] = c;
      } else if (c < second_cost[k]) {
        second_cost[k] = c;
      }
    }
  }
  std::sort(cand.begin(), cand.end(), [](const Cand& a, const Cand& b) { return std::tie(a.cost, a.k, a.l) < std::tie(b.cost, b.k, b.l); });
  std::vector<char> obs_used(obs.size(), 0), lm_used(landmarks.size(), 0);
  for (const Cand& c : cand) {
    if (obs_used[static_cast<std::size_t>(c.k)] || lm_used[static_cast<std::size_t>(c.l)]) continue;
    obs_used[static_cast<std::size_t>(c.k)] = lm_used[static_cast<std::size_t>(c.l)] = 1;
    const bool with_d = obs[static_cast<std::size_t>(c.k)].d.has_value();
    const auto k = static_cast<std::size_t>(c.k);
    s.matches.push_back({c.k, c.l, with_d, second_cost[k] - best_cost[k] < o.ambiguity_margin});
    ++s.inliers;
    if (with_d) ++s.distance_inliers;
    s.score += with_d ? 2.0 : 1.0;
    s.cost += c.cost;
  }
  return s;
}

// Gauss-Newton on the matches' bearing and distance residuals; the covariance is the inverse of the
// normal matrix.
void refine(Scored& s, const std::vector<Obs>& obs, const std::vector<Vec2>& landmarks,
            const RelocalizationOptions& o) {
  Eigen::Vector3d x(s.pose.x, s.pose.y, s.pose.theta);
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  // The unambiguous matches, when they are enough to fix the pose (else all).
  int clear = 0;
  for (const Match& m : s.matches) clear += m.ambiguous ? 0 : (m.with_distance ? 2 : 1);
  const bool all = clear < 4;
  for (int it = 0; it < 5; ++it) {
    A.setZero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (const Match& m : s.matches) {
      if (m.ambiguous && !all) continue;
      const Obs& z = obs[static_cast<std::size_t>(m.obs)];
      const PointObservationModel pm = observePoint(x, landmarks[static_cast<std::size_t>(m.landmark)]);
      const double wb = 1.0 / (o.bearing_sigma_rad * o.bearing_sigma_rad);
      const double nb = wrapAngle(z.az - pm.bearing_rad);
      A += wb * pm.H_bearing.transpose() * pm.H_bearing;
      b += wb * pm.H_bearing.transpose() * nb;
      if (m.with_distance) {
        const double wr = 1.0 / (z.sd * z.sd);
        A += wr * pm.H_range.transpose() * pm.H_range;
        b += wr * pm.H_range.transpose() * (*z.d - pm.range_m);
      }
    }
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0)) return;
    const Eigen::Vector3d dx = ldlt.solve(b);
    if (!dx.allFinite()) return;
    x += dx;
    x.z() = wrapAngle(x.z());
    if (dx.head<2>().norm() < 1e-6 && std::abs(dx.z()) < 1e-7) break;
  }
  s.pose = Pose2(x.x(), x.y(), x.z());
  s.cov = A.inverse();
}

}  // namespace

std::optional<RelocalizationResult> relocalize(const std::vector<Vec2>& landmarks,
                                               const std::vector<EdgeObservation>& detections,
                                               const RelocalizationOptions& o) {
  o.validate();
  std::vector<Obs> obs;
  std::vector<int> ranged;  // indices into obs with a distance
  for (const EdgeObservation& e : detections) {
    if (!std::isfinite(e.azimuth_rad)) continue;
    Obs z;
    z.az = wrapAngle(e.azimuth_rad);
    if (e.distance_m && std::isfinite(*e.distance_m) && *e.distance_m > 0.0) {
      const double d = *e.distance_m;
      z.d = d;
      z.sd = o.distance_sigma_floor_m + o.distance_sigma_rel * d + o.distance_sigma_quad_per_m * d * d;
      z.p = d * Vec2(std::cos(z.az), std::sin(z.az));
      ranged.push_back(static_cast<int>(obs.size()));
    }
    obs.push_back(z);
  }
  if (static_cast<int>(ranged.size()) < o.min_distance_inliers) return std::nullopt;

  // Every pair of map edges by its length, for the look-up of pairs as long as a pair of points.
  struct LPair {
    double len;
    int a, b;
  };
  std::vector<LPair> lpairs;
  for (std::size_t a = 0; a < landmarks.size(); ++a)
    for (std::size_t b = a + 1; b < landmarks.size(); ++b)
      lpairs.push_back({(landmarks[b] - landmarks[a]).norm(), static_cast<int>(a), static_cast<int>(b)});
  std::sort(lpairs.begin(), lpairs.end(),
            [](const LPair& x, const LPair& y) { return std::tie(x.len, x.a, x.b) < std::tie(y.len, y.a, y.b); });

  std::vector<Scored> scored;
  std::size_t hypotheses = 0;
  for (std::size_t i = 0; i < ranged.size(); ++i)
    for (std::size_t j = i + 1; j < ranged.size(); ++j) {
      const Obs& zi = obs[static_cast<std::size_t>(ranged[i])];
      const Obs& zj = obs[static_cast<std::size_t>(ranged[j])];
      const Vec2 dp = zj.p - zi.p;
      const double len = dp.norm();
      if (len < o.min_pair_separation_m) continue;
      const double tol = o.gate_sigmas * std::hypot(zi.sd, zj.sd);
      // The hypothesis' own uncertainty: its position from the two distances, its heading from their
      // separation.
      const double sxy = std::max(zi.sd, zj.sd), sth = std::hypot(zi.sd, zj.sd) / len;
      auto it = std::lower_bound(lpairs.begin(), lpairs.end(), len - tol,
                                 [](const LPair& p, double v) { return p.len < v; });
      for (; it != lpairs.end() && it->len <= len + tol; ++it) {
        for (int flip = 0; flip < 2; ++flip) {
          const Vec2& La = landmarks[static_cast<std::size_t>(flip ? it->b : it->a)];
          const Vec2& Lb = landmarks[static_cast<std::size_t>(flip ? it->a : it->b)];
          const Vec2 dl = Lb - La;
          const double th = wrapAngle(std::atan2(dl.y(), dl.x()) - std::atan2(dp.y(), dp.x()));
          const Pose2 rot(0.0, 0.0, th);
          const Vec2 t = 0.5 * (La + Lb) - rot.rotate(0.5 * (zi.p + zj.p));
          ++hypotheses;
          Scored s = scorePose(Pose2(t.x(), t.y(), th), obs, landmarks, o, sxy, sth);
          if (s.distance_inliers >= o.min_distance_inliers) scored.push_back(std::move(s));
        }
      }
    }
  if (scored.empty()) return std::nullopt;
  // The best first: the higher score, then the closer fit (ties by pose, so the order of the hypotheses
  // does not matter).
  auto better = [](const Scored& x, const Scored& y) {
    return std::tie(y.score, x.cost, x.pose.x, x.pose.y, x.pose.theta) <
           std::tie(x.score, y.cost, y.pose.x, y.pose.y, y.pose.theta);
  };
  std::sort(scored.begin(), scored.end(), better);
  // Many pairs give the same pose: keep the best of each distinct pose, then the best of these.
  auto distinct = [&](const Pose2& a, const Pose2& b) {
    const Pose2 d = relativePose(a, b);
    return std::hypot(d.x, d.y) > o.distinct_position_m || std::abs(d.theta) > o.distinct_heading_rad;
  };
  std::vector<Scored> kept;
  for (Scored& s : scored) {
    if (static_cast<int>(kept.size()) >= o.refine_best) break;
    bool is_new = true;
    for (const Scored& k : kept) is_new = is_new && distinct(k.pose, s.pose);
    if (is_new) kept.push_back(std::move(s));
  }
  scored = std::move(kept);
  // Refine on the inliers, match again with the refined pose's own uncertainty, refine once more.
  for (Scored& s : scored) {
    refine(s, obs, landmarks, o);
    const Eigen::Matrix3d cov = s.cov;  // the refined pose's (or the hypothesis' own, when refining failed)
    const double sxy = std::sqrt(std::max(0.0, 0.5 * (cov(0, 0) + cov(1, 1)))), sth = std::sqrt(std::max(0.0, cov(2, 2)));
    s = scorePose(s.pose, obs, landmarks, o, sxy, sth);
    refine(s, obs, landmarks, o);
  }
  std::sort(scored.begin(), scored.end(), better);
  const Scored& best = scored.front();
  double runner = 0.0;
  for (std::size_t k = 1; k < scored.size(); ++k) {
    if (distinct(best.pose, scored[k].pose)) {
      runner = scored[k].score;
      break;
    }
  }
  const int with_d = static_cast<int>(ranged.size());
  if (best.inliers < o.min_inliers || best.distance_inliers < o.min_distance_inliers ||
      best.distance_inliers < o.min_inlier_share * with_d || best.score - runner < o.min_score_margin)
    return std::nullopt;
  RelocalizationResult r;
  r.pose = best.pose;
  r.cov = best.cov;
  r.score = best.score;
  r.inliers = best.inliers;
  r.distance_inliers = best.distance_inliers;
  r.runner_up_score = runner;
  r.hypotheses = hypotheses;
  return r;
}

}  // namespace selfloc::omni
