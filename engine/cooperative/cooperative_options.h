#pragma once
// The knobs of the distributed cooperative filter (paper section 5).
#include <cstddef>

namespace selfloc::coop {

struct DistributedFilterOptions {
  // Worker threads of the robot's own task_arena for the O(n) update of its cross-correlations (the
  // "multi-robot update" kernel, P4). 0: all cores. One block a robot is a 3x3 product, so a thread
  // pays off only for thousands of robots; results are identical at every count (no reductions).
  int threads = 1;
  // Robots per parallel chunk of that update (>= 1).
  std::size_t grain = 2048;
  void validate() const;  // InvalidArgument for threads < 0 or grain == 0
};

}  // namespace selfloc::coop
