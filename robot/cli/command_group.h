#pragma once
// A group of subcommands that parses its own arguments (CLI11): `selfloc NAME ...` hands argv from NAME
// on to run(). The groups are listed in robot/cli/selfloc_main.cpp; each lives in robot/cli/NAME_command.cpp.
namespace selfloc::cli {

struct CommandGroup {
  const char* name;
  const char* summary;  // one line for `selfloc --help`
  // argv[0] is the group's name. Returns the exit code; throws selfloc::Error on bad input (main prints
  // "selfloc: error: ..." and exits 1).
  int (*run)(int argc, char** argv);
};

}  // namespace selfloc::cli
