#pragma once
// A bucket grid over grown pieces (grown_obstacles.h) for the two questions planning asks many
// times: does a segment enter a piece, and is a point inside one. The grid covers the pieces' bounding
// box; a segment is walked bucket by bucket (Amanatides & Woo 1987) and stops at the first piece it
// enters. Pieces can be added; the grid re-covers itself when they reach past its box.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/planning/grown_obstacles.h"
#include "engine/geometry/pose2.h"

namespace selfloc::planning {

// True when the open segment a -> b passes deeper than `tolerance` into the piece (an interval of
// positive length of it does). A segment along a side or through a vertex only touches.
bool segmentEntersPiece(const ConvexPiece& piece, const Vec2& a, const Vec2& b, double tolerance);

class PieceIndex {
 public:
  // Per-caller marks so that a piece in several buckets is tested once per query; one per thread.
  struct Scratch {
    std::vector<std::uint32_t> mark;
    std::uint32_t stamp = 0;
  };

  PieceIndex() = default;
  PieceIndex(const std::vector<ConvexPiece>* pieces, double bucket_m, double tolerance);
  // Indexes pieces [first, pieces->size()) too (they were appended to the vector).
  void indexFrom(std::size_t first);

  bool segmentBlocked(const Vec2& a, const Vec2& b, Scratch& scratch) const;
  // The largest depth of p inside any piece other than `except` (negative: outside all of them).
  double depth(const Vec2& p, std::size_t except = static_cast<std::size_t>(-1)) const;
  double tolerance() const { return tolerance_; }

 private:
  void cover(const Vec2& lo, const Vec2& hi);
  void insert(std::size_t k);
  long bx(double x) const;
  long by(double y) const;

  const std::vector<ConvexPiece>* pieces_ = nullptr;
  double bucket_ = 0.5, tolerance_ = 1e-7;
  Vec2 origin_ = Vec2::Zero();
  long nx_ = 0, ny_ = 0;
  std::vector<std::vector<std::uint32_t>> buckets_;
  std::size_t indexed_ = 0;
};

}  // namespace selfloc::planning
