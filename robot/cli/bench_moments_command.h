#pragma once
// `selfloc bench moments [--threads N] [--json FILE]`: the moment image of eq. 9 on one 768 x 576 RGB
// frame, in one run: composed of OpenCV calls (the baseline), the dense kernel and the sparse kernel,
// against the machine's memory-bandwidth limit for one pass over the frame and its outputs.
namespace selfloc::cli {

// argv[0] is "moments". Returns the exit code.
int runBenchMoments(int argc, char** argv);

}  // namespace selfloc::cli
