#include "tools/startrack/external_commands.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>

namespace startrack::cli {
namespace {

struct ExternalCommand {
  std::string_view name;
  std::string_view summary;
};

// One row per helper executable built by tools/startrack/CMakeLists.txt.
constexpr ExternalCommand kExternalCommands[] = {
    {"calibrate",
     "Calibrate the sensor model (and its installation on the base) against the stars; "
     "--remote asks a running startrackd (see startrack calibrate --help)"},
    {"monitor", "Print startrackd's DDS output live (see startrack monitor --help)"},
    {"fakecam", "A GigE Vision camera simulator on 127.0.0.1 (see startrack fakecam --help)"},
    {"status",
     "The latest health and calibration state of every startrackd on DDS, one-shot; exit code "
     "by state (see startrack status --help)"},
    {"calibration",
     "List and show the calibrations of the state directory; roll a startrackd back to one "
     "(see startrack calibration --help)"},
    {"navsim",
     "A simulated INS publishing startrack/BaseAttitude beside a startrackd on its sim source "
     "(see startrack navsim --help)"},
};

}  // namespace

void add_external_command_summaries(CLI::App& app) {
  for (const ExternalCommand& command : kExternalCommands) {
    app.add_subcommand(std::string(command.name), std::string(command.summary));
  }
}

int exec_external_command(int argc, char** argv) {
  if (argc < 2) return -1;
  const std::string_view wanted = argv[1];
  for (const ExternalCommand& command : kExternalCommands) {
    if (wanted != command.name) continue;
    std::error_code error;
    const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
    if (error) {
      std::fprintf(stderr, "startrack: internal error: cannot read /proc/self/exe: %s\n",
                   error.message().c_str());
      return 3;
    }
    const std::string helper =
        (self.parent_path() / ("startrack-" + std::string(command.name))).string();
    ::execv(helper.c_str(), argv);
    std::fprintf(stderr, "startrack: internal error: cannot run %s for `startrack %s`: %s\n",
                 helper.c_str(), argv[1], std::strerror(errno));
    return 3;
  }
  return -1;
}

}  // namespace startrack::cli
