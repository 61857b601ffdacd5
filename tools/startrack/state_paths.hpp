#pragma once
// Where the CLI's development state lives (catalog, pattern database, calibrations):
// $STARTRACK_STATE_DIR, else the build's state folder. Shared by `startrack` and its helper
// executables (external_commands.hpp).

#include <filesystem>
#include <string>

namespace startrack::cli {

std::filesystem::path state_dir();

// state_dir()/patterns.stpdb: `db build`, `solve` and `calibrate` use it by default.
std::string default_database_path();

}  // namespace startrack::cli
