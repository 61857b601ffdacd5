// startrack: the command-line interface of the startrack star-sensor attitude service.

#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>

#include "core/common/input_error.hpp"
#include "tools/startrack/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "startrack: star-sensor attitude for ships. Catalog, simulation, star extraction,\n"
      "identification, attitude and calibration against the stars.",
      "startrack"};
  app.set_version_flag("--version", std::string("startrack ") + STARTRACK_VERSION);
  app.require_subcommand(1);
  startrack::cli::add_catalog_command(app);
  startrack::cli::add_simulate_command(app);
  startrack::cli::add_extract_command(app);
  startrack::cli::add_db_command(app);
  startrack::cli::add_solve_command(app);
  startrack::cli::add_calibrate_command(app);
  startrack::cli::add_monitor_command(app);
  startrack::cli::add_fakecam_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const startrack::InputError& e) {
    std::fprintf(stderr, "startrack: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "startrack: internal error: %s\n", e.what());
    return 3;
  }
  return 0;
}
