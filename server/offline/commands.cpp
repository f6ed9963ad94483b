#include "server/offline/commands.hpp"
#include "server/offline/decompose_command.hpp"

namespace basintwin::server {

void register_offline_commands(CLI::App& app) {
  // Offline subcommands register here as they land (one line each).
  register_cases_command(app);
  register_simulate_command(app);
  register_decompose_command(app);
  register_mooring_stiffness_command(app);
  register_calibrate_command(app);
  register_tank_command(app);
}

}  // namespace basintwin::server
