#pragma once
// `selfloc floorcam ...`: the floor camera's subcommands (paper section 2, CAMERA.md section 1).
// The group is a small table of subcommands (floorcam_command.cpp); each entry adds its CLI11
// subcommand with its options and, when chosen, sets the action that runs after parsing.
#include <functional>

namespace CLI {
class App;
}

namespace selfloc::cli {

// argv[0] is "floorcam". Returns the exit code; throws selfloc::Error on bad input.
int runFloorcamCommand(int argc, char** argv);

// What a chosen subcommand runs once all arguments are parsed (returns the exit code).
using FloorcamAction = std::function<int()>;
// Adds one or more subcommands to `group`; each sets `action` from its callback when chosen.
using FloorcamRegistrar = void (*)(CLI::App& group, FloorcamAction& action);

// This file's subcommands: calibrate, compare, simulate.
void addFloorcamCalibrationCommands(CLI::App& group, FloorcamAction& action);
// The image analysis half (floorana, robot/cli/floorcam_analysis_command.cpp): analyze, map, evaluate.
void addFloorcamAnalysisCommands(CLI::App& group, FloorcamAction& action);

}  // namespace selfloc::cli
