#pragma once
// `selfloc plan`: path planning on a map (paper section 2.3), exploration of a simulated floor plan,
// and the planning benchmark. argv[0] is "plan".
namespace selfloc::cli {

int runPlanCommand(int argc, char** argv);

}  // namespace selfloc::cli
