#include "engine/mapping/segment_map.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <string>
#include <tuple>

#include "engine/error.h"

namespace selfloc {

void SegmentMergeOptions::validate() const {
  if (!(max_angle > 0 && max_angle < std::numbers::pi / 2))
    throw InvalidArgument("segment merge max_angle must be in (0, pi/2)");
  if (!(max_distance > 0 && std::isfinite(max_distance)))
    throw InvalidArgument("segment merge max_distance must be > 0 and finite");
  if (!(max_gap >= 0 && std::isfinite(max_gap)))
    throw InvalidArgument("segment merge max_gap must be >= 0 and finite");
  if (min_support < 1) throw InvalidArgument("segment merge min_support must be >= 1");
  if (max_rounds < 1) throw InvalidArgument("segment merge max_rounds must be >= 1");
}

namespace {

constexpr double kMinLength = 1e-9;      // metres: shorter segments have no direction
constexpr double kMaxCoordinate = 1e9;   // metres: keeps cell indices far from overflow
constexpr double kBaseCell = 0.5;        // metres: grid cell, unless the link reach needs more
constexpr double kMaxCellsPerAxis = 8192;  // a huge extent coarsens the grid instead of exhausting memory

// A segment of the current round with what the tests need, computed once, and the input segments it
// stands for: every fit is over those (rounds never fit fits, so tolerances do not compound and a
// wall seen ten times weighs ten times its length).
struct Item {
  Segment s;
  Vec2 u = Vec2::UnitX();  // unit direction
  double length = 0.0;
  std::vector<std::uint32_t> members;  // indices into the canonical input, ascending
};

// Canonical order: longest first, then by coordinates. Everything downstream iterates in this order,
// so the result does not depend on the order the caller listed the segments in.
bool canonicalLess(const Item& x, const Item& y) {
  if (x.length != y.length) return x.length > y.length;
  return std::tie(x.s.a.x(), x.s.a.y(), x.s.b.x(), x.s.b.y()) <
         std::tie(y.s.a.x(), y.s.a.y(), y.s.b.x(), y.s.b.y());
}

Item makeItem(const Segment& s, std::vector<std::uint32_t> members = {}) {
  Item it;
  it.s = s;
  it.length = s.length();
  it.u = (s.b - s.a) / it.length;
  it.members = std::move(members);
  return it;
}

// The shorter segment `s` against the line of the longer `l` (see SegmentMergeOptions).
bool linkedTo(const Segment& l, const Vec2& lu, double l_len, const Segment& s, const Vec2& su,
              double cos_max_angle, const SegmentMergeOptions& o) {
  if (lu.dot(su) < cos_max_angle) return false;
  const Vec2 n(-lu.y(), lu.x());
  const Vec2 pa = s.a - l.a, pb = s.b - l.a;
  if (std::abs(n.dot(pa)) > o.max_distance || std::abs(n.dot(pb)) > o.max_distance) return false;
  const double ta = lu.dot(pa), tb = lu.dot(pb);
  const double gap = std::max(std::min(ta, tb) - l_len, -std::max(ta, tb));
  return gap <= o.max_gap;
}

bool linked(const Item& x, const Item& y, double cos_max_angle, const SegmentMergeOptions& o) {
  if (x.length > y.length) return linkedTo(x.s, x.u, x.length, y.s, y.u, cos_max_angle, o);
  if (y.length > x.length) return linkedTo(y.s, y.u, y.length, x.s, x.u, cos_max_angle, o);
  // Equal lengths: neither line is the better one, so both must hold (keeps the test symmetric).
  return linkedTo(x.s, x.u, x.length, y.s, y.u, cos_max_angle, o) &&
         linkedTo(y.s, y.u, y.length, x.s, x.u, cos_max_angle, o);
}

// The length-weighted total-least-squares line of `members`, each a uniform mass along its extent
// (second moment about its midpoint: length^3 / 12 along its direction), directed like the members'
// length-weighted mean direction, cut at the extreme projections of their ends. One member is
// returned unchanged.
Segment fitLine(const std::vector<Item>& inputs, const std::vector<std::uint32_t>& members) {
  const std::size_t count = members.size();
  if (count == 1) return inputs[members[0]].s;
  double w = 0;
  Vec2 c = Vec2::Zero(), mean_dir = Vec2::Zero();
  for (std::size_t k = 0; k < count; ++k) {
    const Item& it = inputs[members[k]];
    w += it.length;
    c += it.length * it.s.midpoint();
    mean_dir += it.length * it.u;
  }
  c /= w;
  double sxx = 0, sxy = 0, syy = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const Item& it = inputs[members[k]];
    const Vec2 m = it.s.midpoint() - c;
    const double l = it.length, along = l * l * l / 12.0;
    sxx += l * m.x() * m.x() + along * it.u.x() * it.u.x();
    sxy += l * m.x() * m.y() + along * it.u.x() * it.u.y();
    syy += l * m.y() * m.y() + along * it.u.y() * it.u.y();
  }
  const double theta = 0.5 * std::atan2(2.0 * sxy, sxx - syy);
  Vec2 d(std::cos(theta), std::sin(theta));
  if (d.dot(mean_dir) < 0) d = -d;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t k = 0; k < count; ++k) {
    const Item& it = inputs[members[k]];
    for (const Vec2& p : {it.s.a, it.s.b}) {
      const double t = d.dot(p - c);
      lo = std::min(lo, t), hi = std::max(hi, t);
    }
  }
  const Segment fit{c + lo * d, c + hi * d};
  // Only a degenerate cluster projects to a point; its longest member (the first) stands for it.
  return fit.length() >= kMinLength ? fit : inputs[members[0]].s;
}

// Whether every member lies within the tolerances of the fitted line: transitive links can chain
// segments that no single line explains (an arc of short pieces, a staircase of parallel offsets).
bool fitsAll(const std::vector<Item>& inputs, const std::vector<std::uint32_t>& members, const Segment& fit,
             double cos_max_angle, const SegmentMergeOptions& o) {
  const std::size_t count = members.size();
  const Vec2 d = fit.unitDirection();
  const Vec2 n(-d.y(), d.x());
  for (std::size_t k = 0; k < count; ++k) {
    const Item& it = inputs[members[k]];
    if (it.u.dot(d) < cos_max_angle) return false;
    if (std::abs(n.dot(it.s.a - fit.a)) > o.max_distance || std::abs(n.dot(it.s.b - fit.a)) > o.max_distance)
      return false;
  }
  return true;
}

// The candidate pairs: a uniform grid whose cells list the segments passing near them, keyed also by
// a direction bin at least max_angle wide, so only segments in the same or adjacent bins are compared.
class MergeGrid {
 public:
  MergeGrid(const std::vector<Item>& items, const SegmentMergeOptions& o) {
    // Linked segments come within sqrt(max_gap^2 + max_distance^2) <= max_gap + max_distance of each
    // other, so the midpoint of their closest points is within `half` of both. A segment is listed in
    // every cell that comes within `half` of it (in x and in y), so the cell holding that midpoint
    // lists both.
    const double half = 0.5 * (o.max_gap + o.max_distance) + 1e-9;
    double xmin = 0, xmax = 0, ymin = 0, ymax = 0;
    for (std::size_t i = 0; i < items.size(); ++i) {
      const Segment& s = items[i].s;
      if (i == 0) xmin = xmax = s.a.x(), ymin = ymax = s.a.y();
      xmin = std::min({xmin, s.a.x(), s.b.x()}), xmax = std::max({xmax, s.a.x(), s.b.x()});
      ymin = std::min({ymin, s.a.y(), s.b.y()}), ymax = std::max({ymax, s.a.y(), s.b.y()});
    }
    cell_ = std::max({kBaseCell, 2.0 * half, (xmax - xmin) / kMaxCellsPerAxis, (ymax - ymin) / kMaxCellsPerAxis});
    x0_ = xmin - half - cell_, y0_ = ymin - half - cell_;
    const auto ncx = static_cast<std::uint64_t>((xmax + half - x0_) / cell_) + 2;
    // 1.001: atan2 and the cosine test may disagree in the last bits at exactly max_angle. At most
    // 2^kBinBits bins: finer would only cost memory (wider bins are still correct).
    bins_ = std::clamp(static_cast<int>(2.0 * std::numbers::pi / (o.max_angle * 1.001)), 3, 1 << kBinBits);
    const double bin_width = 2.0 * std::numbers::pi / bins_;

    // (key = cell << kBinBits | bin, segment), generated in segment order.
    std::vector<std::pair<std::uint64_t, std::uint32_t>> entries;
    entries.reserve(items.size() * 8);
    for (std::uint32_t i = 0; i < items.size(); ++i) {
      const Segment& s = items[i].s;
      const double dir = std::atan2(items[i].u.y(), items[i].u.x());
      const auto bin = static_cast<std::uint64_t>(
          std::clamp(static_cast<int>((dir + std::numbers::pi) / bin_width), 0, bins_ - 1));
      // Row by row: the part of the segment within `half` of the row's band, widened by `half`.
      const Vec2 d = s.b - s.a;
      const long cy0 = cellY(std::min(s.a.y(), s.b.y()) - half), cy1 = cellY(std::max(s.a.y(), s.b.y()) + half);
      for (long cy = cy0; cy <= cy1; ++cy) {
        double t0 = 0, t1 = 1;
        if (d.y() != 0) {
          const double lo = y0_ + static_cast<double>(cy) * cell_ - half, hi = lo + cell_ + 2 * half;
          t0 = (lo - s.a.y()) / d.y(), t1 = (hi - s.a.y()) / d.y();
          if (t0 > t1) std::swap(t0, t1);
          t0 = std::max(t0, 0.0), t1 = std::min(t1, 1.0);
          if (t0 > t1) continue;
        }
        const double xa = s.a.x() + t0 * d.x(), xb = s.a.x() + t1 * d.x();
        const long cx0 = cellX(std::min(xa, xb) - half), cx1 = cellX(std::max(xa, xb) + half);
        for (long cx = cx0; cx <= cx1; ++cx) {
          const std::uint64_t cell = static_cast<std::uint64_t>(cy) * ncx + static_cast<std::uint64_t>(cx);
          entries.push_back({cell << kBinBits | bin, i});
        }
      }
    }
    std::sort(entries.begin(), entries.end());

    // Entries by cell (then bin, then segment); each segment's entries; each entry's cell range.
    keys_.resize(entries.size());
    items_.resize(entries.size());
    cell_of_.resize(entries.size());
    for (std::size_t k = 0; k < entries.size(); ++k) {
      if (k == 0 || (entries[k].first >> kBinBits) != (entries[k - 1].first >> kBinBits))
        cell_start_.push_back(static_cast<std::uint32_t>(k));
      cell_of_[k] = static_cast<std::uint32_t>(cell_start_.size() - 1);
      keys_[k] = entries[k].first;
      items_[k] = entries[k].second;
    }
    cell_start_.push_back(static_cast<std::uint32_t>(entries.size()));
    seg_start_.assign(items.size() + 1, 0);
    for (const auto& e : entries) ++seg_start_[e.second + 1];
    std::partial_sum(seg_start_.begin(), seg_start_.end(), seg_start_.begin());
    seg_entries_.resize(entries.size());
    std::vector<std::uint32_t> fill(seg_start_.begin(), seg_start_.end() - 1);
    for (std::size_t k = 0; k < entries.size(); ++k) seg_entries_[fill[entries[k].second]++] = static_cast<std::uint32_t>(k);
  }

  // Calls f(j) for every j > i that shares a cell with i in the same or an adjacent direction bin,
  // once per j. `stamp` is caller-owned scratch of one entry per segment, none equal to i on entry.
  template <class F>
  void forEachCandidate(std::uint32_t i, std::vector<std::uint32_t>& stamp, F&& f) const {
    const auto visit = [&](const std::uint64_t* from, const std::uint64_t* to) {
      for (const std::uint32_t* it = items_.data() + (from - keys_.data()), *end = it + (to - from); it != end; ++it) {
        const std::uint32_t j = *it;
        if (j <= i || stamp[j] == i) continue;
        stamp[j] = i;
        f(j);
      }
    };
    const std::uint64_t last_bin = static_cast<std::uint64_t>(bins_ - 1);
    for (std::uint32_t e = seg_start_[i]; e < seg_start_[i + 1]; ++e) {
      const std::uint32_t k = seg_entries_[e];
      const std::uint64_t* cell_begin = keys_.data() + cell_start_[cell_of_[k]];
      const std::uint64_t* cell_end = keys_.data() + cell_start_[cell_of_[k] + 1];
      const std::uint64_t* own = keys_.data() + k;
      const std::uint64_t key = *own, bin = key & kBinMask, base = key & ~kBinMask;
      // Bins b-1 .. b+1 are contiguous in the cell; the wrap-around neighbour is at the other end.
      const std::uint64_t* lo = std::lower_bound(cell_begin, own, bin > 0 ? key - 1 : key);
      const std::uint64_t* hi = std::upper_bound(own, cell_end, bin < last_bin ? key + 1 : key);
      visit(lo, hi);
      if (bin == 0) visit(std::lower_bound(hi, cell_end, base | last_bin), cell_end);
      if (bin == last_bin) visit(cell_begin, std::upper_bound(cell_begin, lo, base));
    }
  }

 private:
  static constexpr int kBinBits = 12;
  static constexpr std::uint64_t kBinMask = (std::uint64_t{1} << kBinBits) - 1;
  long cellX(double x) const { return static_cast<long>((x - x0_) / cell_); }
  long cellY(double y) const { return static_cast<long>((y - y0_) / cell_); }

  double cell_ = kBaseCell, x0_ = 0, y0_ = 0;
  int bins_ = 3;
  std::vector<std::uint64_t> keys_;        // per entry, sorted: cell << kBinBits | bin
  std::vector<std::uint32_t> items_;       // per entry: the segment
  std::vector<std::uint32_t> cell_of_;     // per entry: its cell, into cell_start_
  std::vector<std::uint32_t> cell_start_;  // per cell: its first entry
  std::vector<std::uint32_t> seg_start_, seg_entries_;  // per segment: its entries
};

std::uint32_t findRoot(std::vector<std::uint32_t>& parent, std::uint32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

// One round: link, cluster, refit (or split). Returns the merged items in canonical order.
std::vector<Item> mergeRound(const std::vector<Item>& inputs, const std::vector<Item>& items,
                             double cos_max_angle, const SegmentMergeOptions& o, std::size_t& pairs_tested) {
  const auto n = static_cast<std::uint32_t>(items.size());
  std::vector<std::uint32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0u);
  {
    const MergeGrid grid(items, o);
    std::vector<std::uint32_t> stamp(n, std::numeric_limits<std::uint32_t>::max());
    for (std::uint32_t i = 0; i < n; ++i)
      grid.forEachCandidate(i, stamp, [&](std::uint32_t j) {
        ++pairs_tested;
        if (!linked(items[i], items[j], cos_max_angle, o)) return;
        const std::uint32_t ri = findRoot(parent, i), rj = findRoot(parent, j);
        // The smaller index is the root, so clusters come out in the order of their first item.
        if (ri < rj) parent[rj] = ri;
        else if (rj < ri) parent[ri] = rj;
      });
  }
  // Items of each cluster, contiguous and in index (canonical) order.
  std::vector<std::uint32_t> root(n), start(n + 1, 0), order(n);
  for (std::uint32_t i = 0; i < n; ++i) ++start[(root[i] = findRoot(parent, i)) + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::uint32_t i = 0; i < n; ++i) order[fill[root[i]]++] = i;
  }
  const auto membersOf = [&](const std::uint32_t* first, const std::uint32_t* last) {
    std::vector<std::uint32_t> m;
    for (const std::uint32_t* k = first; k != last; ++k)
      m.insert(m.end(), items[*k].members.begin(), items[*k].members.end());
    std::sort(m.begin(), m.end());
    return m;
  };

  std::vector<Item> out;
  out.reserve(n);
  std::vector<std::vector<std::uint32_t>> parts;  // input members of each part of a split cluster
  std::vector<Item> part_lines;
  for (std::uint32_t r = 0; r < n; ++r) {
    const std::uint32_t* first = order.data() + start[r];
    const std::uint32_t* last = order.data() + start[r + 1];
    if (first == last) continue;
    if (last - first == 1) {
      out.push_back(items[*first]);
      continue;
    }
    std::vector<std::uint32_t> members = membersOf(first, last);
    const Segment fit = fitLine(inputs, members);
    if (fitsAll(inputs, members, fit, cos_max_angle, o)) {
      out.push_back(makeItem(fit, std::move(members)));
      continue;
    }
    // Greedy split, longest item first (items are in canonical order).
    parts.clear();
    part_lines.clear();
    for (const std::uint32_t* k = first; k != last; ++k) {
      const Item& it = items[*k];
      std::size_t p = 0;
      while (p < parts.size() && !linked(part_lines[p], it, cos_max_angle, o)) ++p;
      if (p == parts.size()) {
        parts.emplace_back();
        part_lines.emplace_back();
      }
      parts[p].insert(parts[p].end(), it.members.begin(), it.members.end());
      part_lines[p] = makeItem(fitLine(inputs, parts[p]));
    }
    for (auto& part : parts) {
      std::sort(part.begin(), part.end());  // the canonical order every other fit sums in
      const Segment fit_p = fitLine(inputs, part);
      out.push_back(makeItem(fit_p, std::move(part)));
    }
  }
  std::sort(out.begin(), out.end(), canonicalLess);
  return out;
}

}  // namespace

bool segmentsMergeable(const Segment& s1, const Segment& s2, const SegmentMergeOptions& options) {
  options.validate();
  if (s1.length() < kMinLength || s2.length() < kMinLength) return false;
  return linked(makeItem(s1), makeItem(s2), std::cos(options.max_angle), options);
}

SegmentMergeResult mergeSegmentsWithSupport(const std::vector<Segment>& segments,
                                            const SegmentMergeOptions& options) {
  options.validate();
  if (segments.size() >= std::numeric_limits<std::uint32_t>::max())
    throw InvalidArgument("mergeSegments: too many segments (" + std::to_string(segments.size()) + ")");
  std::vector<Item> inputs;
  inputs.reserve(segments.size());
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const Segment& s = segments[i];
    for (double v : {s.a.x(), s.a.y(), s.b.x(), s.b.y()})
      if (!std::isfinite(v) || std::abs(v) > kMaxCoordinate)
        throw InvalidArgument("mergeSegments: segment " + std::to_string(i) +
                              " has a coordinate that is not finite or beyond 1e9 m");
    if (s.length() >= kMinLength) inputs.push_back(makeItem(s));
  }
  std::sort(inputs.begin(), inputs.end(), canonicalLess);
  for (std::uint32_t i = 0; i < inputs.size(); ++i) inputs[i].members = {i};

  SegmentMergeResult result;
  const double cos_max_angle = std::cos(options.max_angle);
  std::vector<Item> items = inputs;
  while (!items.empty() && result.rounds < options.max_rounds) {
    ++result.rounds;
    std::vector<Item> merged = mergeRound(inputs, items, cos_max_angle, options, result.pairs_tested);
    const bool merged_any = merged.size() < items.size();
    items = std::move(merged);
    if (!merged_any) break;
  }
  for (const Item& it : items) {
    if (it.members.size() < options.min_support) continue;
    result.segments.push_back(it.s);
    result.support.push_back(it.members.size());
  }
  return result;
}

std::vector<Segment> mergeSegments(const std::vector<Segment>& segments, const SegmentMergeOptions& options) {
  return mergeSegmentsWithSupport(segments, options).segments;
}

}  // namespace selfloc
