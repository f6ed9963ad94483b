// The offline tools of basintwin-server: subcommands that run the engine and the analysis
// without a server (simulate, decompose, cases, mooring-stiffness, calibrate, tank). Each lives in its own file and registers
// itself on the application here.
#pragma once

#include <CLI/CLI.hpp>

namespace basintwin::server {

// Adds every offline subcommand to app.
void register_offline_commands(CLI::App& app);

// One per offline tool, each in its own file.
void register_cases_command(CLI::App& app);
void register_simulate_command(CLI::App& app);
void register_mooring_stiffness_command(CLI::App& app);
void register_calibrate_command(CLI::App& app);
void register_tank_command(CLI::App& app);

}  // namespace basintwin::server
