#pragma once
// The commands `startrack` runs as separate executables, git-style: `startrack monitor ARGS`
// executes `startrack-monitor monitor ARGS` from the folder of the running `startrack`. They
// need libraries a one-image `startrack extract` or `solve` process must not load: Cyclone DDS
// (monitor, calibrate --remote), Ceres (calibrate), Aravis and OpenCV's imgproc (fakecam).
// `startrack --help` lists them with a one-line summary; `startrack CMD --help` is the
// helper's own help.

#include <CLI/CLI.hpp>

namespace startrack::cli {

// Adds a placeholder subcommand per external command (for --help only).
void add_external_command_summaries(CLI::App& app);

// When argv[1] names an external command, replaces this process by its executable (never
// returns on success; prints the reason and returns 3 when the executable cannot be run).
// Returns -1 when argv[1] is not an external command.
int exec_external_command(int argc, char** argv);

}  // namespace startrack::cli
