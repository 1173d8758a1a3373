#pragma once
// Protocol P4 of BENCHMARK.md (thread scaling) for the four parallel kernels, with this machine's
// physical limits measured in the same run:
//   evaluation   Matcher::evaluate on the corner candidates of protocol P1's pairs (section 4)
//   gaussian     sumGaussians on the hypotheses of protocol P2's queries (section 2.4)
//   moments      MomentKernel::dense on camera-size RGB frames (eq. 9, section 2)
//   cooperative  steps 2-3 of the distributed update (eqs. 23-25, section 5) for every robot of a fleet
// and, optionally, the whole commands pairs, relocalize and integrate at 1 and 2 threads.
//
// Each repetition runs every thread count once, in turn (1, 2, .., N, then again), so a change of load
// from other processes falls on all counts alike; a kernel's throughput at T threads is the median over
// the repetitions. `identical` compares every output of every pass at T threads with the 1-thread pass,
// bit for bit.
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace selfloc::bench {

struct ScalingOptions {
  // A CARMEN log for the evaluation and Gaussian kernels and the commands, or "generated": a simulated
  // building (laser scans of a generated floor plan, with reference poses).
  std::string log = "../shared/datasets/intel-corrected.log.gz";
  bool fallback_to_generated = true;  // a missing log (the default one) becomes "generated"
  int threads_max = 0;                // 1..threads_max; 0: the hardware's cores
  int reps = 5;                       // repetitions (the median is reported)
  std::size_t pairs = 200;            // evaluation: P1 pairs, spread over the log (0: all)
  std::size_t queries = 40;           // gaussian: P2 queries, spread over the log (0: all)
  int image_width_px = 768, image_height_px = 576;  // moments: the floor camera's frame (paper: 768 x 576)
  int frames = 8;                     // moments: frames a pass
  int window_px = 7;                  // moments: MomentImageOptions::window_px
  int robots = 200;                   // cooperative: fleet size
  int measurements = 40;              // cooperative: relative-pose measurements a pass
  std::size_t robot_grain = 8;        // cooperative: robots per task of steps 2 and 3
  double stream_mb = 96;              // memory limit: the triad's three arrays, MB in all
  double fma_gflop = 2.0;             // arithmetic limit: GFLOP each thread runs a repetition
  bool commands = false;              // also time pairs, relocalize, integrate at 1 and 2 threads
  std::size_t command_pairs = 150, command_queries = 20, command_scans = 400;  // their limits
  // InvalidArgument naming the option (as --name) for a value outside its domain.
  void validate() const;
};

// A machine limit measured at 1..N threads.
struct MachineLimits {
  std::vector<int> threads;
  std::vector<double> triad_gbps;  // STREAM triad a = b + s c, 24 bytes an element, best repetition
  std::vector<double> fma_gflops;  // independent fused multiply-add chains, best repetition
  std::string fma_isa;             // "avx2+fma" or "baseline"
};

struct KernelScaling {
  std::string name, description, unit;  // unit of throughput, e.g. "candidates/s"
  std::size_t items_per_pass = 0;
  std::vector<int> threads;
  std::vector<double> throughput;               // median over the repetitions, per thread count
  std::vector<std::vector<double>> rep_throughput;  // every repetition
  std::vector<double> speedup, efficiency;      // against 1 thread
  // The fastest repetition at each count and its speed-up: on a loaded machine the nearest to what the
  // kernel does when it has the cores (the median is the headline).
  std::vector<double> throughput_best, speedup_best;
  // Cores the pass got: process CPU time / wall time (median), and the throughput per core got
  // against 1 thread's: below `threads` cores the machine's load, not the kernel, held it back.
  std::vector<double> cores_used, cpu_efficiency;
  double speedup_max = 0;
  bool identical = true;
  // Estimated work per item (the derivation is in docs/bench.md) and the fraction of the machine's
  // limit it reaches at each thread count: bytes against the triad, flops against the FMA peak.
  double bytes_per_item = 0, flops_per_item = 0;
  std::vector<double> bandwidth_fraction, arithmetic_fraction;
  std::string bound;  // "memory" or "arithmetic": the limit that is nearer
  // Measured explanations: e.g. serial_fraction (of the 1-thread time) and the speed-up Amdahl's law
  // predicts from it, tasks per pass.
  std::vector<std::pair<std::string, double>> diagnostics;
  std::string note;
};

struct CommandScaling {
  std::string name, workload;
  double seconds_1 = 0, seconds_2 = 0;
  double speedup = 0;  // seconds_1 / seconds_2
  double cores_1 = 0, cores_2 = 0;  // process CPU time / wall time of each run
  bool identical = true;  // the same estimates at both thread counts
};

struct ScalingReport {
  std::string machine, log;
  unsigned hardware_threads = 0;
  double load_before = 0, load_after = 0;  // 1-minute load average
  int reps = 0;
  MachineLimits limits;
  std::vector<KernelScaling> kernels;
  std::vector<CommandScaling> commands;
};

// Runs the suite; `progress` gets one line per step (may be empty). Throws InvalidArgument for bad
// options, IoError / ParseError for a log that cannot be read.
ScalingReport runScaling(const ScalingOptions& options, const std::function<void(const std::string&)>& progress = {});

std::string scalingTable(const ScalingReport& report);
std::string scalingJson(const ScalingReport& report);
// Speed-up against threads per kernel with the ideal line, drawn with OpenCV, written atomically.
void writeScalingPng(const ScalingReport& report, const std::string& path);

}  // namespace selfloc::bench
