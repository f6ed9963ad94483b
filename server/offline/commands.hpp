// The offline tools of basintwin-server: subcommands that run the engine and the analysis
// without a server (simulate, decompose, cases, mooring-stiffness, calibrate, tank). Each lives in
// its own file and registers itself on the application here.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "engine/cases/catalog.hpp"

namespace basintwin::server {

// What the offline tools share when they take `--spec FILE` or `--case NAME`:
// the text of the spec file (std::runtime_error "--spec: cannot read PATH" when it cannot be
// read);
std::string read_spec_text(const std::string& path);
// the case that text describes, data files it names read relative to the file's folder
// (std::runtime_error "PATH:\n" followed by every problem when it is not valid);
cases::CaseSpec parse_spec_file(const cases::Catalog& catalog, const std::string& path,
                                const std::string& text);
// a catalogue case by name (std::runtime_error naming the known cases when it has none).
cases::CaseSpec catalogue_case(const cases::Catalog& catalog, const std::string& name);

// Adds every offline subcommand to app.
void register_offline_commands(CLI::App& app);

// One per offline tool, each in its own file.
void register_cases_command(CLI::App& app);
void register_simulate_command(CLI::App& app);
void register_mooring_stiffness_command(CLI::App& app);
void register_calibrate_command(CLI::App& app);
void register_tank_command(CLI::App& app);

}  // namespace basintwin::server
