// startrack: the command-line interface of the startrack star-sensor attitude service.
// This executable holds the commands a one-image process needs (catalog, simulate, extract,
// db, solve); the others run as helper executables (external_commands.hpp).

#include "tools/startrack/commands.hpp"
#include "tools/startrack/external_commands.hpp"
#include "tools/startrack/run_cli.hpp"

int main(int argc, char** argv) {
  using namespace startrack::cli;
  if (const int status = exec_external_command(argc, argv); status >= 0) return status;
  return run_cli(argc, argv,
                 {add_catalog_command, add_simulate_command, add_extract_command, add_db_command,
                  add_solve_command, add_external_command_summaries});
}
