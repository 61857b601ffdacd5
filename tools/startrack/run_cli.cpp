#include "tools/startrack/run_cli.hpp"

#include <cstdio>
#include <exception>
#include <string>

#include "core/common/input_error.hpp"
#include "core/common/version.hpp"

namespace startrack::cli {

int run_cli(int argc, char** argv, std::initializer_list<Registration> registrations) {
  CLI::App app{
      "startrack: star-sensor attitude for ships. Catalog, simulation, star extraction,\n"
      "identification, attitude and calibration against the stars.",
      "startrack"};
  app.set_version_flag("--version", std::string("startrack ") + startrack::software_version());
  app.require_subcommand(1);
  for (Registration add : registrations) add(app);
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

}  // namespace startrack::cli
