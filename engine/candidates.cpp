#include "engine/candidates.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>

#include "engine/error.h"

namespace selfloc {

Generator parseGenerator(const std::string& name) {
  if (name == "successive") return Generator::Successive;
  if (name == "random") return Generator::Random;
  if (name == "perpendicular") return Generator::Perpendicular;
  if (name == "all") return Generator::All;
  throw InvalidArgument("unknown generator '" + name +
                        "' (expected successive, random, perpendicular or all)");
}

std::string generatorName(Generator g) {
  switch (g) {
    case Generator::Successive: return "successive";
    case Generator::Random: return "random";
    case Generator::Perpendicular: return "perpendicular";
    case Generator::All: return "all";
  }
  return "?";
}

void GeneratorOptions::validate() const {
  if (!(amplitude_tolerance > 0)) throw InvalidArgument("amplitude_tolerance must be > 0");
  if (histogram_buckets < 4) throw InvalidArgument("histogram_buckets must be >= 4");
  if (histogram_spread < 0 || 2 * histogram_spread + 1 > histogram_buckets / 2)
    throw InvalidArgument("histogram_spread must be >= 0 and small against the bucket count");
  if (random_initial_pool < 2) throw InvalidArgument("random_initial_pool must be >= 2");
  if (random_draws_per_segment < 1) throw InvalidArgument("random_draws_per_segment must be >= 1");
}

OrientationHistogram orientationHistogram(const std::vector<Segment>& segments, int buckets) {
  OrientationHistogram h;
  h.length.assign(buckets, 0.0);
  h.segments.assign(buckets, {});
  for (int i = 0; i < static_cast<int>(segments.size()); ++i) {
    const int k = std::min(buckets - 1,
                           static_cast<int>(segments[i].orientation() / std::numbers::pi * buckets));
    h.length[k] += segments[i].length();
    h.segments[k].push_back(i);
  }
  h.principal = static_cast<int>(std::max_element(h.length.begin(), h.length.end()) - h.length.begin());
  return h;
}

std::vector<Corner> perpendicularGeneratorCorners(const std::vector<Segment>& segments,
                                                  const CornerOptions& corners,
                                                  const GeneratorOptions& options) {
  const int K = options.histogram_buckets;
  const OrientationHistogram h = orientationHistogram(segments, K);
  auto near = [&](int centre) {
    std::vector<int> out;
    for (int d = -options.histogram_spread; d <= options.histogram_spread; ++d) {
      const auto& b = h.segments[((centre + d) % K + K) % K];
      out.insert(out.end(), b.begin(), b.end());
    }
    std::sort(out.begin(), out.end());
    return out;
  };
  const std::vector<int> principal = near(h.principal), normal = near(h.normal());
  std::vector<Corner> out;
  for (int i : principal)
    for (int j : normal)
      if (auto c = makeCorner(segments, std::min(i, j), std::max(i, j), corners)) out.push_back(*c);
  return out;
}

std::vector<Corner> randomGeneratorCorners(const std::vector<Segment>& segments, std::size_t pool,
                                           const CornerOptions& corners,
                                           const GeneratorOptions& options, std::mt19937& rng) {
  const std::size_t n = segments.size();
  if (n < 2) return {};
  // Longest first: "we assign high probability to be picked up to longest segments, since they carry
  // the most precise information". Ties broken by index so the order is deterministic.
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return segments[a].length() > segments[b].length(); });
  pool = std::min(pool, n);
  std::vector<double> weight(pool);
  for (std::size_t k = 0; k < pool; ++k) weight[k] = segments[order[k]].length();
  std::discrete_distribution<std::size_t> pick(weight.begin(), weight.end());
  std::set<std::pair<int, int>> seen;
  std::vector<Corner> out;
  const std::size_t draws = options.random_draws_per_segment * pool;
  for (std::size_t d = 0; d < draws; ++d) {
    const int a = order[pick(rng)], b = order[pick(rng)];
    if (a == b) continue;
    const auto key = std::minmax(a, b);
    if (!seen.insert(key).second) continue;
    if (auto c = makeCorner(segments, key.first, key.second, corners)) out.push_back(*c);
  }
  return out;
}

std::vector<Corner> mergeCorners(const std::vector<std::vector<Corner>>& lists) {
  std::set<std::pair<int, int>> seen;
  std::vector<Corner> out;
  for (const auto& list : lists)
    for (const Corner& c : list)
      if (seen.insert(std::minmax(c.seg_a, c.seg_b)).second) out.push_back(c);
  return out;
}

void pairCorners(const std::vector<Corner>& corners1, const std::vector<Corner>& corners2,
                 double amplitude_tolerance, std::vector<Candidate>& out) {
  for (int i = 0; i < static_cast<int>(corners1.size()); ++i)
    for (int j = 0; j < static_cast<int>(corners2.size()); ++j)
      if (std::abs(corners1[i].amplitude - corners2[j].amplitude) < amplitude_tolerance)
        out.push_back({cornerTransform(corners1[i], corners2[j]), i, j});
}

namespace {

// Indices of the segments at least `min_length` long, at most the `limit` longest (0: all; ties by
// index), in index order.
std::vector<int> longSegments(const std::vector<Segment>& segments, double min_length, std::size_t limit) {
  std::vector<int> out;
  for (int i = 0; i < static_cast<int>(segments.size()); ++i)
    if (segments[i].length() >= min_length) out.push_back(i);
  if (limit > 0 && out.size() > limit) {
    std::stable_sort(out.begin(), out.end(),
                     [&](int a, int b) { return segments[a].length() > segments[b].length(); });
    out.resize(limit);
    std::sort(out.begin(), out.end());
  }
  return out;
}

}  // namespace

void pairSegmentEnds(const std::vector<Segment>& segments1, const std::vector<Segment>& segments2,
                     double min_length, std::size_t max_segments, std::vector<Candidate>& out) {
  const std::vector<int> i1 = longSegments(segments1, min_length, max_segments);
  const std::vector<int> i2 = longSegments(segments2, min_length, max_segments);
  for (int i : i1)
    for (int j : i2) {
      // Directed segments: the side seen is on the left in both maps, so one rotation per pair.
      const Pose2 R(0, 0, segments1[i].direction() - segments2[j].direction());
      for (const auto& [p1, p2] : {std::pair{segments1[i].a, segments2[j].a},
                                   std::pair{segments1[i].b, segments2[j].b}}) {
        const Vec2 t = p1 - R.rotate(p2);
        out.push_back({Pose2(t.x(), t.y(), R.theta), kSegmentEndCandidate, kSegmentEndCandidate});
      }
    }
}

}  // namespace selfloc
