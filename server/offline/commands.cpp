#include "server/offline/commands.hpp"

namespace basintwin::server {

void register_offline_commands(CLI::App& app) {
  // Offline subcommands register here as they land (one line each).
  (void)app;
}

}  // namespace basintwin::server
