// Placeholder: `startrack monitor` is being built (issue 6/7); registers nothing yet.
#include "tools/startrack/commands.hpp"

namespace startrack::cli {

void add_monitor_command(CLI::App&) {}

}  // namespace startrack::cli
