#pragma once
// `selfloc coop ...`: cooperative localization of n robots (paper section 5): one robot of the
// distributed filter over DDS (`coop robot`), the n robots of a simulated hall against the centralized
// filter (`coop simulate`), the time and memory sweep over n (`coop scaling`), and the paper's two-robot
// experiment with the laser simulator (`coop paper`).
namespace selfloc {

// argv[0] is "coop". Returns the exit code; throws selfloc::Error on bad input.
int runCoopCommand(int argc, char** argv);

}  // namespace selfloc
