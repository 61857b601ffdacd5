// startrack-navsim: `startrack navsim` as its own executable (see external_commands.hpp), run by
// `startrack` with the same arguments.

#include "tools/startrack/commands.hpp"
#include "tools/startrack/run_cli.hpp"

int main(int argc, char** argv) {
  return startrack::cli::run_cli(argc, argv, {startrack::cli::add_navsim_command});
}
