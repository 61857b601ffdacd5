#pragma once
// The one entry point every startrack executable shares: `startrack` itself and the helper
// executables `startrack-<command>` it runs for the commands whose libraries a one-image
// process must not load (see external_commands.hpp). It builds the CLI11 app from the given
// registrations, parses, and maps errors to exit codes: 2 for bad input (InputError), 3 for
// an internal error.

#include <CLI/CLI.hpp>

#include <initializer_list>

namespace startrack::cli {

using Registration = void (*)(CLI::App&);

int run_cli(int argc, char** argv, std::initializer_list<Registration> registrations);

}  // namespace startrack::cli
