#pragma once
// `selfloc serve --map MAP [--listen HOST:PORT] [--threads N]`: the live localization service.
namespace selfloc::cli {
int runServeCommand(int argc, char** argv);
}
