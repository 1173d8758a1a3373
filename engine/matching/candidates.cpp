#include "engine/matching/candidates.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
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

void addRotation(std::vector<double>& rotations, double theta, double bin) {
  if (std::none_of(rotations.begin(), rotations.end(),
                   [&](double r) { return std::abs(wrapAngle(r - theta)) < bin; }))
    rotations.push_back(theta);
}

std::vector<double> rotationHypotheses(const std::vector<Segment>& segments1,
                                       const std::vector<Segment>& segments2, double min_length,
                                       std::size_t max_segments, double bin, std::size_t count) {
  if (!(bin > 0)) throw InvalidArgument("rotation hypothesis bin must be > 0");
  const int nb = std::max(3, static_cast<int>(std::lround(2 * std::numbers::pi / bin)));
  const double width = 2 * std::numbers::pi / nb;
  std::vector<double> weight(nb, 0.0), moment(nb, 0.0);  // per bin: length, length * offset from centre
  const std::vector<int> i1 = longSegments(segments1, min_length, max_segments);
  const std::vector<int> i2 = longSegments(segments2, min_length, max_segments);
  for (int i : i1)
    for (int j : i2) {
      const double theta = wrapAngle(segments1[i].direction() - segments2[j].direction());
      const int b =
          std::clamp(static_cast<int>(std::floor((theta + std::numbers::pi) / width)), 0, nb - 1);
      const double w = std::min(segments1[i].length(), segments2[j].length());
      weight[b] += w;
      moment[b] += w * (theta - (-std::numbers::pi + (b + 0.5) * width));
    }
  auto at = [&](int b) { return (b % nb + nb) % nb; };
  std::vector<double> sum(nb);
  for (int b = 0; b < nb; ++b) sum[b] = weight[at(b - 1)] + weight[b] + weight[at(b + 1)];
  std::vector<double> out;
  std::vector<int> picked;
  while (out.size() < count) {
    int best = -1;
    for (int b = 0; b < nb; ++b) {
      if (!(sum[b] > 0)) continue;
      bool apart = true;
      for (int p : picked) {
        const int d = std::abs(b - p);
        apart = apart && std::min(d, nb - d) >= 3;
      }
      if (apart && (best < 0 || sum[b] > sum[best])) best = b;
    }
    if (best < 0) break;
    picked.push_back(best);
    // The length-weighted mean rotation of the three bins, each contribution measured from the
    // centre bin's centre (no wrap-around trouble).
    double m = 0;
    for (int d = -1; d <= 1; ++d) m += moment[at(best + d)] + d * width * weight[at(best + d)];
    out.push_back(wrapAngle(-std::numbers::pi + (best + 0.5) * width + m / sum[best]));
  }
  return out;
}

void PointVoteOptions::validate() const {
  if (!(window > 0)) throw InvalidArgument("point vote window must be > 0");
  if (!(cell > 0) || window / cell > 1000)
    throw InvalidArgument("point vote cell must be > 0 and >= window / 1000");
  if (!(nms_translation >= 0)) throw InvalidArgument("point vote nms_translation must be >= 0");
}

namespace {

// The first point of `points` in each square cell of side `cell`, cells in key order.
std::vector<Vec2> thinned(const std::vector<Vec2>& points, double cell) {
  std::vector<std::pair<std::pair<long, long>, std::size_t>> keyed;
  keyed.reserve(points.size());
  for (std::size_t k = 0; k < points.size(); ++k)
    keyed.push_back({{static_cast<long>(std::floor(points[k].x() / cell)),
                      static_cast<long>(std::floor(points[k].y() / cell))}, k});
  std::sort(keyed.begin(), keyed.end());
  std::vector<Vec2> out;
  for (std::size_t k = 0; k < keyed.size(); ++k)
    if (k == 0 || keyed[k].first != keyed[k - 1].first) out.push_back(points[keyed[k].second]);
  return out;
}

// A square grid of translations, n x n cells of side `cell`, the middle one centred on zero.
struct TranslationGrid {
  double cell;
  long n;
  double origin;
  TranslationGrid(double window, double c)
      : cell(c), n(2 * static_cast<long>(std::ceil(window / c)) + 1),
        origin(-(static_cast<double>(n / 2) + 0.5) * c) {}
  std::size_t size() const { return static_cast<std::size_t>(n * n); }
  Vec2 centre(long x, long y) const {
    return {origin + (static_cast<double>(x) + 0.5) * cell,
            origin + (static_cast<double>(y) + 0.5) * cell};
  }
};

// Every pair of a point of `thin` and a point of `points2` turned by `theta` votes for the
// translation that puts the one on the other.
void vote(const TranslationGrid& g, const std::vector<Vec2>& thin, const std::vector<Vec2>& points2,
          double theta, std::vector<std::uint32_t>& votes) {
  std::fill(votes.begin(), votes.end(), 0u);
  const PoseApplier R(Pose2(0, 0, theta));
  const double inv = 1.0 / g.cell;
  for (const Vec2& p2 : points2) {
    const Vec2 q = R.rotate(p2);
    for (const Vec2& p1 : thin) {
      const double fx = (p1.x() - q.x() - g.origin) * inv, fy = (p1.y() - q.y() - g.origin) * inv;
      if (fx < 0 || fy < 0 || fx >= g.n || fy >= g.n) continue;
      ++votes[static_cast<std::size_t>(static_cast<long>(fy) * g.n + static_cast<long>(fx))];
    }
  }
}

// The 3x3 sums of `votes`, separably (along rows, then along columns).
void boxSums(long n, const std::vector<std::uint32_t>& votes, std::vector<std::uint32_t>& rows,
             std::vector<std::uint32_t>& box) {
  for (long y = 0; y < n; ++y)
    for (long x = 0; x < n; ++x) {
      const std::uint32_t* row = &votes[y * n];
      rows[y * n + x] = row[x] + (x > 0 ? row[x - 1] : 0u) + (x + 1 < n ? row[x + 1] : 0u);
    }
  for (long y = 0; y < n; ++y)
    for (long x = 0; x < n; ++x)
      box[y * n + x] = rows[y * n + x] + (y > 0 ? rows[(y - 1) * n + x] : 0u) +
                       (y + 1 < n ? rows[(y + 1) * n + x] : 0u);
}

// The local maxima of `box` (no neighbour greater) as (value, cell), the strongest `limit` of them,
// strongest first (ties: lower cell; a total order, so the same ones every time).
std::vector<std::pair<std::uint32_t, long>> strongestMaxima(long n,
                                                            const std::vector<std::uint32_t>& box,
                                                            std::size_t limit) {
  std::vector<std::pair<std::uint32_t, long>> maxima;
  for (long y = 0; y < n; ++y)
    for (long x = 0; x < n; ++x) {
      const std::uint32_t b = box[y * n + x];
      if (b == 0) continue;
      bool peak = true;
      for (long v = std::max(0L, y - 1); v <= std::min(n - 1, y + 1) && peak; ++v)
        for (long u = std::max(0L, x - 1); u <= std::min(n - 1, x + 1); ++u)
          if (box[v * n + u] > b) { peak = false; break; }
      if (peak) maxima.push_back({b, y * n + x});
    }
  const std::size_t head = std::min(maxima.size(), limit);
  std::partial_sort(maxima.begin(), maxima.begin() + static_cast<long>(head), maxima.end(),
                    [](const auto& a, const auto& b) {
                      return a.first > b.first || (a.first == b.first && a.second < b.second);
                    });
  maxima.resize(head);
  return maxima;
}

// The vote-weighted centroid of the 3x3 cells around (x, y): finer than a cell.
Vec2 centroid(const TranslationGrid& g, const std::vector<std::uint32_t>& votes, long x, long y) {
  Vec2 sum(0, 0);
  double w = 0;
  for (long v = std::max(0L, y - 1); v <= std::min(g.n - 1, y + 1); ++v)
    for (long u = std::max(0L, x - 1); u <= std::min(g.n - 1, x + 1); ++u) {
      const double c = votes[v * g.n + u];
      sum += c * g.centre(u, v);
      w += c;
    }
  return sum / w;
}

}  // namespace

void pointVoteCandidates(const std::vector<Vec2>& points1, const std::vector<Vec2>& points2,
                         const std::vector<double>& rotations, const PointVoteOptions& options,
                         std::vector<Candidate>& out, std::vector<double>& votes) {
  options.validate();
  if (points1.empty() || points2.empty()) return;
  const std::vector<Vec2> thin = thinned(points1, options.cell);
  const TranslationGrid g(options.window, options.cell);
  std::vector<std::uint32_t> grid(g.size()), rows(g.size()), box(g.size());
  for (double theta : rotations) {
    vote(g, thin, points2, theta, grid);
    boxSums(g.n, grid, rows, box);
    // The strongest maxima, each kept when `nms_translation` from every kept one (a few times as
    // many maxima as peaks wanted are enough: neighbours of a kept one are the ones skipped).
    std::vector<Vec2> kept;
    for (const auto& [b, k] : strongestMaxima(g.n, box, 8 * options.per_rotation)) {
      if (kept.size() >= options.per_rotation) break;
      const Vec2 centre = g.centre(k % g.n, k / g.n);
      bool apart = true;
      for (const Vec2& p : kept) apart = apart && (p - centre).norm() >= options.nms_translation;
      if (!apart) continue;
      kept.push_back(centre);
      const Vec2 t = centroid(g, grid, k % g.n, k / g.n);
      out.push_back({Pose2(t.x(), t.y(), theta), kPointVoteCandidate, kPointVoteCandidate});
      votes.push_back(static_cast<double>(b));
    }
  }
}

}  // namespace selfloc
