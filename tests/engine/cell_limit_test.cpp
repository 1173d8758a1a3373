// Every grid and index refuses an absurd size before it allocates (issue #19 items 1 and 2): each case
// below would otherwise take gigabytes or hang, so a quick InvalidArgument naming the grid is the test.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "engine/error.h"
#include "engine/grid/cell_limit.h"
#include "engine/grid/likelihood_field.h"
#include "engine/grid/occupancy_grid.h"
#include "engine/grid/vote_grid.h"
#include "engine/localization/voting_localizer.h"
#include "engine/matching/evaluation.h"
#include "engine/points/point_map.h"

namespace selfloc {
namespace {

// Expects f to throw InvalidArgument whose message contains `part`.
template <class F>
void expectRefused(F&& f, const std::string& part) {
  try {
    f();
    FAIL() << "no error; expected one containing '" << part << "'";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

// A small room and one wall `far` metres away on both axes (a far segment in a segment map).
std::vector<Segment> roomAndFarWall(double far) {
  std::vector<Segment> s{{{0, 0}, {4, 0}}, {{4, 0}, {4, 3}}, {{4, 3}, {0, 3}}, {{0, 3}, {0, 0}}};
  for (int k = 0; k < 20; ++k) s.push_back({{0.5 + 0.1 * k, 1.0}, {0.5 + 0.1 * k, 2.0}});  // > grid_above
  s.push_back({{far, far}, {far + 2, far}});
  return s;
}

// Restores the process-wide cap after a test changes it.
struct CapGuard {
  std::size_t saved = maxCells();
  ~CapGuard() { setMaxCells(saved); }
};

TEST(CellLimit, DefaultAndSetter) {
  CapGuard g;
  EXPECT_EQ(maxCells(), kDefaultMaxCells);
  EXPECT_THROW(setMaxCells(0), InvalidArgument);
  EXPECT_THROW(setMaxCells((std::size_t{1} << 31) + 1), InvalidArgument);
  setMaxCells(1000);
  EXPECT_EQ(maxCells(), 1000u);
  EXPECT_NO_THROW(checkCells(10, 100, "grid"));
  expectRefused([] { checkCells(10, 101, "the test grid"); }, "the test grid: 10 x 101 cells is more than max_cells = 1000");
  expectRefused([] { checkCells(1.0 / 0.0, 1, "g"); }, "not finite");
  expectRefused([] { checkCells(0.0 / 0.0, 1, "g"); }, "not finite");
}

TEST(CellLimit, SegmentIndexOfAHugeMap) {
  // resolution: 1e12 in a map_server YAML makes walls 1e12 m long (issue #19 item 1: a hang).
  std::vector<Segment> m;
  for (int k = 0; k < 20; ++k) m.push_back({{0, 1e12 * k}, {1e12, 1e12 * k}});
  expectRefused([&] { SegmentIndex index(m, 0.5); }, "segment index");
  expectRefused([] { SegmentIndex index(roomAndFarWall(1e5), 0.5); }, "segment index");
  expectRefused([] { SegmentIndex index(roomAndFarWall(1e300), 0.5); }, "segment index");
  // One long diagonal wall in a small bounding box of cells is still bounded by its visits.
  CapGuard g;
  setMaxCells(10000);
  std::vector<Segment> d(20, Segment{{0, 0}, {90, 90}});
  expectRefused([&] { SegmentIndex index(d, 0.5); }, "bounding boxes");
  EXPECT_NO_THROW(SegmentIndex index(roomAndFarWall(5), 0.5));
}

TEST(CellLimit, LikelihoodFieldOfAFarSegment) {
  // 20 km away: 1.58 GB and 20 s before the old check (issue #19 item 2); 1000 km: std::bad_alloc.
  for (double far : {2e4, 1e6, 1e300})
    expectRefused([&] { LikelihoodField f(roomAndFarWall(far), LikelihoodFieldOptions{}); }, "likelihood field");
}

TEST(CellLimit, LocalizerOfAFarMap) {
  for (double far : {1e6, 1e300})
    expectRefused([&] { VotingLocalizer l(roomAndFarWall(far)); }, "max_cells");
}

TEST(CellLimit, VoteGridGrowth) {
  CapGuard g;
  setMaxCells(100 * 100);
  VoteGridOptions o;
  o.resolution = 0.1;
  VoteGrid grid(o);
  EXPECT_NO_THROW(grid.addRay({0.0, 0.0}, {5.0, 5.0}, true));
  expectRefused([&] { grid.addRay({0.0, 0.0}, {50.0, 50.0}, true); }, "vote grid");
}

TEST(CellLimit, OccupancyGridSize) {
  CapGuard g;
  setMaxCells(1000);
  OccupancyGrid grid;
  grid.resolution = 0.05;
  grid.width = 100;
  grid.height = 11;
  grid.cells.assign(1100, CellState::Unknown);
  expectRefused([&] { grid.validate(); }, "occupancy grid");
}

TEST(CellLimit, PointMapGrids) {
  // Two clusters of returns `d` metres apart on both axes.
  auto scans = [](double d) {
    ScanPoints near, far;
    for (int k = 0; k < 10; ++k) {
      near.points.push_back({0.1 * k, 0.0}), near.view.push_back({0.0, 1.0});
      far.points.push_back({d + 0.1 * k, d}), far.view.push_back({0.0, 1.0});
    }
    return std::vector<ScanPoints>{near, far};
  };
  // The nearest-point look-up grid (0.3 m cells): 300 km apart used to end in std::bad_alloc.
  expectRefused([&] { PointMap map(scans(3e5)); }, "point map: the look-up grid");
  // The pose search's likelihood grid (0.1 m cells) over a map whose look-up grid (10 m cells) is small.
  PointMapOptions coarse;
  coarse.cell = 10.0;
  coarse.normal_radius = 10.0;  // the neighbourhood grid too
  const std::vector<ScanPoints> s = scans(5000.0);
  const PointMap map(s, coarse);
  PoseSearchOptions o;
  o.max_cells = std::size_t{1} << 62;  // the option allows it: the project-wide cap does not
  expectRefused([&] { searchScanOnMap(map, s[0], Pose2{}, o); }, "pose search: the point map's likelihood grid");
}

}  // namespace
}  // namespace selfloc
