#pragma once
// Where the CLI's state lives (catalog, pattern database, calibrations): $STARTRACK_STATE_DIR,
// else the installed state directory (generated/install_paths.hpp: /var/lib/startrack, the
// daemon's too). Shared by `startrack` and its helper executables (external_commands.hpp). A
// build tree's state (build/state, made by scripts/run.sh) is used with
// STARTRACK_STATE_DIR=build/state or explicit --catalog/--db.

#include <filesystem>
#include <string>

namespace startrack::cli {

std::filesystem::path state_dir();

// state_dir()/catalog.stcat: `catalog`, `simulate` and `db build` use it by default.
std::string default_catalog_path();

// state_dir()/patterns.stpdb: `db build`, `solve` and `calibrate` use it by default.
std::string default_database_path();

}  // namespace startrack::cli
