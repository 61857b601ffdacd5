#pragma once
// Each subcommand of the `startrack` CLI registers itself on the top-level app.
// A registration adds the subcommand, its options and its callback; the callback throws
// startrack::InputError for bad input (main prints it and exits 2).

#include <CLI/CLI.hpp>

namespace startrack::cli {

void add_catalog_command(CLI::App& app);      // catalog build | info | query
void add_simulate_command(CLI::App& app);     // simulate
void add_extract_command(CLI::App& app);      // extract
void add_db_command(CLI::App& app);           // db build | info
void add_solve_command(CLI::App& app);        // solve
void add_calibrate_command(CLI::App& app);    // calibrate (and calibrate --remote)
void add_monitor_command(CLI::App& app);      // monitor
void add_fakecam_command(CLI::App& app);      // fakecam
void add_status_command(CLI::App& app);       // status
void add_calibration_command(CLI::App& app);  // calibration list | show | rollback
void add_navsim_command(CLI::App& app);       // navsim

}  // namespace startrack::cli
