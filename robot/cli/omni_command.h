#pragma once
// `selfloc omni ...`: the omnidirectional camera (paper section 3, CAMERA.md section 2).
//   omni edges IMAGE --mirror MIRROR.yaml --json OUT    vertical edges of one image
//   omni simulate [PLAN] --mirror cone|multipart|FILE --out DIR    a rendered drive in the contract's layout
//   omni bench [PLAN] --mirror cone|multipart|FILE      CAMERA.md's edge acceptance on random poses + timing
// `selfloc simulate omni ...` is meant as an alias of `omni simulate` (wired in selfloc_main.cpp).
// Tracking and self-localization (`omni tracks`, `omni localize`) join this group through
// registerOmniLocalizeCommands (robot/cli/omni_localize_command.cpp).
#include <CLI/CLI.hpp>
#include <functional>
#include <vector>

namespace selfloc::cli {

int runOmniCommand(int argc, char** argv);

// A subcommand added by another file: `add` creates it on the group's app and returns the action run
// when it was chosen (returning the exit code).
using OmniSubcommandAction = std::function<int()>;
struct OmniSubcommand {
  CLI::App* app;
  OmniSubcommandAction run;
};
// Defined in robot/cli/omni_localize_command.cpp by the tracking/localization work (issue 13's other
// half); until then a weak default in omni_command.cpp adds nothing (remove it when that file lands).
std::vector<OmniSubcommand> registerOmniLocalizeCommands(CLI::App& omni);

}  // namespace selfloc::cli
