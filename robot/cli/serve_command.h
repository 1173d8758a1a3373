#pragma once
// `selfloc serve --map MAP [--listen HOST:PORT] [--threads N] [--config FILE]`: the live localization service.
#include <string>

#include "robot/service/service_options.h"

namespace selfloc::cli {

// What `selfloc serve`'s arguments resolve to: the configuration's service section (--config FILE or
// the defaults) with the options the command line gave laid over it.
struct ServeArguments {
  service::ServerOptions options;
  std::string map_path, name;
};

// Parses them; returns -1 to go on, else the exit code (help printed, or a parse error). Throws
// ParseError naming the configuration file when its service section is out of range.
int parseServeArguments(int argc, char** argv, ServeArguments& out);

int runServeCommand(int argc, char** argv);

}  // namespace selfloc::cli
