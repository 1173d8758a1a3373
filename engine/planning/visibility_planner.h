#pragma once
// The visibility graph of the grown obstacles' vertices and A* on it (paper section 2.3, after
// Latombe 1991): the shortest collision-free polygonal path among the grown obstacles bends only at
// their convex vertices, along lines tangent to the obstacle at both ends. The graph keeps those
// edges only (a tangent, or "reduced", visibility graph), built once; a query joins start and goal
// to it lazily: an edge from the start or to the goal is tested against the obstacles only when A*
// pops it, and the first goal popped is the shortest path (the Euclidean heuristic is consistent).
//
// Obstacles can be added (the map grows, an obstacle appears in front of the robot): the vertices
// they cover go, the edges through them go, and their own vertices are joined to the rest; the graph
// is then the one a build from all the obstacles gives.
//
// Deterministic; the build runs on the planner's own task arena with the same result at every thread
// count. plan() and segmentFree() may be called concurrently; addObstacles() may not.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include <tbb/task_arena.h>

#include "engine/planning/grown_obstacles.h"
#include "engine/planning/path.h"
#include "engine/planning/piece_index.h"
#include "engine/planning/planning_options.h"

namespace selfloc::planning {

class VisibilityPlanner {
 public:
  // threads: 0 = all cores. Throws InvalidArgument for bad options.
  explicit VisibilityPlanner(GrownObstacles obstacles, const VisibilityOptions& options = {}, int threads = 1);

  // Adds obstacles incrementally (see above).
  void addObstacles(const GrownObstacles& more);

  // The shortest path from start to goal; found == false when the goal cannot be reached (the
  // caller checks start and goal with pointFree first: a point inside an obstacle has no path).
  PlanResult plan(const Vec2& start, const Vec2& goal) const;

  // True when the segment enters no grown obstacle / the point lies in none.
  bool segmentFree(const Vec2& a, const Vec2& b) const;
  bool pointFree(const Vec2& p) const;

  std::size_t vertexCount() const;  // vertices of the graph (candidates not covered by a piece)
  std::size_t edgeCount() const;
  // Every edge once, as (lower vertex id, higher vertex id) end points, in id order.
  std::vector<std::pair<Vec2, Vec2>> edges() const;
  const GrownObstacles& obstacles() const { return obstacles_; }
  int threads() const { return threads_; }

 private:
  struct Edge {
    std::uint32_t to;
    double length;
  };
  bool tangentAt(std::size_t v, const Vec2& d) const;
  bool edgeUsable(std::size_t i, std::size_t j, PieceIndex::Scratch& s) const;
  void connect(std::size_t first_new);

  GrownObstacles obstacles_;
  VisibilityOptions options_;
  int threads_ = 1;
  std::unique_ptr<tbb::task_arena> arena_;
  PieceIndex index_;
  std::vector<bool> alive_;
  std::vector<std::vector<Edge>> adj_;
};

}  // namespace selfloc::planning
