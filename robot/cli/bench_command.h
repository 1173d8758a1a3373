#pragma once
// `selfloc bench ...`: the benchmark group.
//   bench scaling  protocol P4 for every parallel kernel, the machine's limits, optionally the commands
//   bench moments  the moment image against its OpenCV composition (bench_moments_command.h)
//   bench plan     the visibility graph against grid A* (`plan bench`)
namespace selfloc::cli {

// argv[0] is "bench". Returns the exit code (1 when `bench scaling` finds a kernel whose results
// differ between thread counts).
int runBenchCommand(int argc, char** argv);

}  // namespace selfloc::cli
