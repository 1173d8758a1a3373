#pragma once
// `selfloc replay LOG --to HOST:PORT [...]`: streams a log into a running service as live robots.
namespace selfloc::cli {
int runReplayCommand(int argc, char** argv);
}
