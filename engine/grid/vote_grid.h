#pragma once
// The vote grid of paper section 2.3: square cells holding a trust vote for their classification as
// free, obstacle or unknown. A cell's vote is RAISED each time the sensor sees through it (a ray passes
// it free) and LOWERED each time a ray ends in it (an obstacle was seen there). Because the vote is a
// running sum, a temporary obstacle (a person walking by) lowers a free cell only a few times and the
// free passes before and after raise it back: moving obstacles fade instead of being painted in.
//
// Cells lie on a fixed lattice anchored at the world origin: cell (cx, cy) covers
// [cx * res, (cx + 1) * res) x [cy * res, (cy + 1) * res). Cell indices are therefore global and
// stable: the grid grows (its bounds expand whenever a ray falls outside them) without moving any cell,
// and an index stays valid for the life of the grid. Deterministic; not thread-safe for writing.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/geometry/pose2.h"

namespace selfloc {

enum class CellState { Unknown, Free, Obstacle };

// Defaults, and why. Votes are counted per OBSERVATION: addRay() votes once per ray; addScan() votes
// each cell at most once per scan (a cell some ray of the scan ends in counts as one obstacle sighting,
// even if neighbouring rays of the same scan graze through it; otherwise one free sighting). A laser
// at 0.5 deg hits a wall cell 2 m away with ~3 rays per scan, so per-ray counting would make a person
// seen in a single scan look like a wall seen three times.
//   - occupied_vote (3) > free_vote (1): a wall cell is passed through by rays that graze it from
//     other viewpoints about as often as it is hit; the stronger obstacle vote keeps walls from eroding.
//   - occupied_threshold (-5): one sighting (-3) is not enough, two (-6) are, in the cell or (with
//     neighbour_support) one in the cell and one from another observation in a neighbouring cell. A
//     wall seen in a few scans is an obstacle; a person crossing unseen space, seen in one scan, is not.
//   - free_threshold (2): two free sightings. A cell already seen free many times (say +20) that a
//     person walks through stays free (+17 after one sighting, +14 after two); a cell where someone
//     stood long enough to become an obstacle returns to unknown after two free passes and to free
//     after a few more (-6 -> -4 -> ... -> +2: eight passes).
//   - min_vote / max_vote (-100 / 100): votes saturate so that old evidence does not last forever: a
//     door open for the whole log (+100) closes in the map after 35 scans that see it closed, and an
//     obstacle seen for the whole log (-100) is removed by 102 free passes.
struct VoteGridOptions {
  double resolution = 0.05;     // metres per cell side; the paper's 5 cm cells
  int free_vote = 1;            // added to a cell each time a ray passes through it; > 0
  int occupied_vote = 3;        // subtracted from a cell each time a ray ends in it; > 0
  int min_vote = -100;          // votes are clamped to [min_vote, max_vote]; min_vote <= 0 <= max_vote
  int max_vote = 100;
  // A ray that hits casts no free vote on the cells whose centres lie this close in front of the
  // surface it hit, or behind it (metres): range noise and pose error of a few centimetres put the
  // surface a cell before or behind from scan to scan, and without the margin the scans that see it
  // one cell further vote its cells free. The surface is the line through the return along the
  // neighbouring returns it is linked to (max_surface_gap; addRay and an unlinked return take it
  // normal to the ray, so the margin is measured along the ray), and the cells are looked for among
  // the last max_hit_margin of the ray: at incidence a to the surface that is hit_margin / sin(a)
  // along the ray. A ray that grazes a wall runs through the cells of its surface for a long way
  // before it ends, and each such pass would be a free vote against the wall. One cell at 5 cm: a
  // wider margin leaves a second unvoted cell in front of the walls, which cuts their surface off the
  // free space.
  double hit_margin = 0.05;
  // How far back along a hit ray the margin reaches (metres), >= hit_margin; = hit_margin gives a
  // fixed margin along the ray whatever the incidence.
  double max_hit_margin = 1.0;
  // Surface links (metres; 0: none). addScan takes two neighbouring returns of a scan to lie on one
  // surface when they are at most this far apart and the surface goes straight on at one end (the
  // step to the return before the first, or after the second, turns by at most 14 degrees from the
  // line between them); the cells between them then count as hit by the scan too, like the cells the
  // returns end in. At grazing incidence the returns of one scan fall several cells apart along a wall
  // (r * angle_increment / sin(incidence): 0.14 m at 4 m, 0.5 deg, 15 deg), so without the links each
  // scan sees a wall as dots, and the dots of different scans rarely meet. At a depth jump (an
  // object's edge in front of a wall) the steps on either side cross the link: never linked. 0.5 m is
  // under the width of a door, so a doorway is not closed.
  double max_surface_gap = 0.5;
  int free_threshold = 2;       // Free when vote >= free_threshold
  int occupied_threshold = -5;  // Obstacle when vote <= occupied_threshold; otherwise see below
  // A cell with one net sighting (occupied_threshold < vote <= -occupied_vote) is an Obstacle when one
  // of its 8 neighbours has at least one too, from ANOTHER observation (the last observation that hit
  // each cell is stored with it), or is an Obstacle by its own vote. A wall seen in two scans whose
  // hits fall in neighbouring cells (range noise, pose error) is then an obstacle in both cells, while
  // a person seen in a single scan is still not: every cell of it was hit by that one scan. false: the
  // thresholds alone.
  bool neighbour_support = true;
  // Throws InvalidArgument unless resolution is finite and positive, both votes are positive,
  // min_vote <= occupied_threshold < free_threshold <= max_vote, min_vote <= 0 <= max_vote, the
  // clamp range fits the grid's 16-bit votes (|vote| <= 32767), hit_margin and max_surface_gap are
  // finite and >= 0, and max_hit_margin is finite and >= hit_margin.
  void validate() const;
};

struct CellIndex {
  long x = 0;
  long y = 0;
  friend bool operator==(const CellIndex&, const CellIndex&) = default;
};

class VoteGrid {
 public:
  // Throws InvalidArgument when options.validate() does.
  explicit VoteGrid(const VoteGridOptions& options = {});

  // One ray from `origin` to `end` (world metres), one observation. The cells the segment crosses are
  // found by exact grid traversal (Amanatides & Woo 1987; a 4-connected path, ties at a cell corner
  // step in x first). Every cell strictly before the end cell gets the free vote (with a hit, those
  // whose centres lie hit_margin or less short of the end excepted: a single ray has no neighbours to
  // tell its incidence, so it is taken as normal); the end cell gets the occupied vote when `hit`,
  // nothing otherwise (a ray without a return: pass end = origin + free range * direction).
  // Grows the grid as needed. Throws InvalidArgument on non-finite points or when the grid would
  // exceed kMaxCells.
  void addRay(const Vec2& origin, const Vec2& end, bool hit);

  // One scan: ray k has bearing angle_min + k * angle_increment in the sensor frame and range
  // ranges[k] metres; a range that is 0 (or negative, or not finite) is invalid. Valid rays are hits.
  // Invalid rays add nothing when free_range_for_invalid is 0, otherwise they are free (no hit) out to
  // that range. Neighbouring returns on one surface are linked (max_surface_gap): the cells between
  // them are hit too, and the hit margin of each grows with its incidence. Votes each cell at most
  // once per scan, a hit over a free pass (see VoteGridOptions). One observation. Throws
  // InvalidArgument on a non-finite pose or angle, or a negative or non-finite free_range_for_invalid.
  void addScan(const Pose2& sensor_pose_in_world, double angle_min, double angle_increment,
               const std::vector<float>& ranges, double free_range_for_invalid = 0.0);

  // The vote of a cell; 0 for a cell never observed (inside the bounds or not).
  int vote(long cx, long cy) const;
  // True once some ray voted on the cell.
  bool observed(long cx, long cy) const;
  // Free / Obstacle by the thresholds and neighbour_support (reads the 8 neighbours of a cell with one
  // net sighting); Unknown in between and for cells never observed.
  CellState state(long cx, long cy) const;
  CellState state(const CellIndex& c) const { return state(c.x, c.y); }

  // Bounds: the smallest cell rectangle holding every observed cell. Cells firstCell() .. firstCell() +
  // (width() - 1, height() - 1). An empty grid has width() == height() == 0.
  long width() const { return empty_ ? 0 : max_.x - min_.x + 1; }
  long height() const { return empty_ ? 0 : max_.y - min_.y + 1; }
  bool empty() const { return empty_; }
  CellIndex firstCell() const { return empty_ ? CellIndex{} : min_; }
  // World coordinates of the lower-left corner of firstCell() (the map_server origin).
  Vec2 origin() const { return cellCorner(firstCell()); }
  double resolution() const { return options_.resolution; }
  const VoteGridOptions& options() const { return options_; }

  // World <-> cell. worldToCell gives the cell containing p; cellCorner its lower-left corner;
  // cellCenter its centre.
  CellIndex worldToCell(const Vec2& p) const;
  Vec2 cellCorner(const CellIndex& c) const;
  Vec2 cellCenter(const CellIndex& c) const;

  // Number of cells in the bounds in the given state (unobserved cells count as Unknown).
  std::size_t count(CellState s) const;

  // The grid refuses to grow past this many cells (2^28: 1 GiB of 4-byte cells, a 16-bit vote and a
  // 16-bit observation stamp; 800 m x 800 m at 5 cm), so one absurd range cannot exhaust memory.
  static constexpr std::size_t kMaxCells = std::size_t{1} << 28;

 private:
  static constexpr std::int16_t kUnobserved = INT16_MIN;
  struct Cell {
    std::int16_t vote = kUnobserved;
    // The last observation that hit the cell: observations are numbered 1 .. 65535 and round again, so
    // two observations exactly a multiple of 65535 apart count as one for neighbour_support (which can
    // only leave a cell Unknown that would have been an Obstacle). 0: never hit.
    std::uint16_t hit = 0;
  };

  // Makes storage cover cells lo .. hi (inclusive), keeping every stored vote at its cell.
  void reserve(const CellIndex& lo, const CellIndex& hi);
  std::size_t storageIndex(long cx, long cy) const;  // cell must be inside storage
  bool inStorage(long cx, long cy) const;
  void applyVote(std::size_t index, long cx, long cy, int delta, std::uint16_t hit);
  std::uint16_t nextStamp();  // 1 .. 65535, one per addRay / addScan call
  // Calls f(cx, cy) for each cell of the segment a -> b (cell units), start to end cell inclusive.
  template <class F>
  void traverse(const Vec2& a, const Vec2& b, F&& f) const;

  VoteGridOptions options_;
  // Storage: a rectangle of cells from store_min_, store_w_ x store_h_, row-major by y, grown with a
  // margin so growth is amortized. The reported bounds (min_ .. max_) are tighter.
  std::vector<Cell> cells_;
  std::uint32_t observations_ = 0;
  CellIndex store_min_;
  long store_w_ = 0, store_h_ = 0;
  CellIndex min_, max_;
  bool empty_ = true;
};

// Intersection over union of the two grids' Free cells (same resolution required; cells on the
// common lattice): how well a map built from estimated poses agrees with one from reference poses.
double freeCellIoU(const VoteGrid& a, const VoteGrid& b);

}  // namespace selfloc
