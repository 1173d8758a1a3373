#include "robot/cli/bench_command.h"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "engine/error.h"
#include "robot/cli/bench_moments_command.h"
#include "robot/cli/bench_scaling.h"
#include "robot/cli/plan_command.h"
#include "robot/io/atomic_file.h"

namespace selfloc::cli {

namespace {

const char* kUsage =
    "usage: selfloc bench scaling [--log FILE|generated] [--threads-max N] [--reps N] [--json FILE] [--png FILE] "
    "[--commands] ...\n"
    "       selfloc bench moments [--threads N] [--json FILE]\n"
    "       selfloc bench plan ...   (the same as `selfloc plan bench`)\n"
    "(selfloc bench SUBCOMMAND --help for the options)\n";

int runScalingCommand(int argc, char** argv) {
  CLI::App app{
      "Protocol P4 of BENCHMARK.md: the throughput of each parallel kernel at 1..N threads (the engine's\n"
      "own thread setting), its speed-up and efficiency, whether every thread count gives bit-identical\n"
      "results, and the fraction of this machine's memory bandwidth (a STREAM triad) or arithmetic peak\n"
      "(FMA chains) it reaches, all measured in the same run. Kernels: evaluation (Matcher::evaluate on\n"
      "P1's corner candidates), gaussian (sumGaussians on P2's hypotheses), moments (the dense moment\n"
      "image of camera frames), cooperative (the distributed update of a fleet). Each repetition runs\n"
      "every thread count in turn; the throughput is the median. --commands also times the whole\n"
      "pairs, relocalize and integrate at 1 and 2 threads. Exit status 1 when a kernel's results differ\n"
      "between thread counts.",
      "bench scaling"};
  bench::ScalingOptions o;
  std::string json_path, png_path, log;
  app.add_option("--log", log,
                 "CARMEN log of the evaluation and Gaussian kernels, or 'generated' (a simulated building; also "
                 "used when the default log is not there)")
      ->default_str(o.log);
  app.add_option("--threads-max", o.threads_max, "largest thread count (0: the hardware's cores)")->capture_default_str();
  app.add_option("--reps", o.reps, "repetitions per thread count (median)")->capture_default_str();
  app.add_option("--pairs", o.pairs, "evaluation: P1 pairs spread over the log (0: all)")->capture_default_str();
  app.add_option("--queries", o.queries, "gaussian: P2 queries spread over the log (0: all)")->capture_default_str();
  app.add_option("--width", o.image_width_px, "moments: frame width (px)")->capture_default_str();
  app.add_option("--height", o.image_height_px, "moments: frame height (px)")->capture_default_str();
  app.add_option("--frames", o.frames, "moments: frames a pass")->capture_default_str();
  app.add_option("--window", o.window_px, "moments: window side (odd, 1..15)")->capture_default_str();
  app.add_option("--robots", o.robots, "cooperative: robots in the fleet")->capture_default_str();
  app.add_option("--measurements", o.measurements, "cooperative: measurements a pass")->capture_default_str();
  app.add_option("--robot-grain", o.robot_grain, "cooperative: robots a task")->capture_default_str();
  app.add_option("--stream-mb", o.stream_mb, "triad: MB of the three arrays together")->capture_default_str();
  app.add_option("--fma-gflop", o.fma_gflop, "FMA peak: GFLOP per thread a repetition")->capture_default_str();
  app.add_flag("--commands", o.commands, "also time pairs, relocalize and integrate at 1 and 2 threads");
  app.add_option("--command-pairs", o.command_pairs, "--commands: P1 pairs")->capture_default_str();
  app.add_option("--command-queries", o.command_queries, "--commands: P2 queries")->capture_default_str();
  app.add_option("--command-scans", o.command_scans, "--commands: scans integrated")->capture_default_str();
  app.add_option("--json", json_path, "also write the figures as JSON");
  app.add_option("--png", png_path, "draw speed-up against threads (PNG)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (!log.empty()) {
    o.log = log;
    o.fallback_to_generated = false;  // a log the user names must be there
  }
  o.validate();
  if (!json_path.empty()) checkOutputFile(json_path, "--json");
  if (!png_path.empty()) checkOutputFile(png_path, "--png");
  const bench::ScalingReport r = bench::runScaling(o, [](const std::string& s) {
    std::fprintf(stderr, "bench scaling: %s\n", s.c_str());
  });
  std::fputs(bench::scalingTable(r).c_str(), stdout);
  if (!json_path.empty()) {
    writeFileAtomically(json_path, bench::scalingJson(r));
    std::printf("wrote %s\n", json_path.c_str());
  }
  if (!png_path.empty()) {
    bench::writeScalingPng(r, png_path);
    std::printf("wrote %s\n", png_path.c_str());
  }
  for (const auto& k : r.kernels)
    if (!k.identical) return 1;
  return 0;
}

}  // namespace

int runBenchCommand(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    std::fputs(kUsage, argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  const std::string sub = argv[1];
  if (sub == "scaling") return runScalingCommand(argc - 1, argv + 1);
  if (sub == "moments") return runBenchMoments(argc - 1, argv + 1);
  if (sub == "plan") {
    // `plan bench ...`: the plan group with its own subcommand.
    std::vector<char*> args(argv, argv + argc);
    static char plan[] = "plan", bench_name[] = "bench";
    args[0] = plan;
    args[1] = bench_name;
    return runPlanCommand(argc, args.data());
  }
  std::fprintf(stderr, "selfloc: error: unknown bench subcommand '%s'\n%s", sub.c_str(), kUsage);
  return 2;
}

}  // namespace selfloc::cli
