// basintwin-server: the BasinTwin service and its offline tools in one binary.
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>

#include "server/offline/commands.hpp"

#ifndef BASINTWIN_VERSION
#define BASINTWIN_VERSION "unknown"
#endif

int main(int argc, char** argv) {
  CLI::App app{"BasinTwin server: focused-wave harmonic-separation campaigns as a service.\n"
               "Offline tools run the engine and the analysis without a server."};
  app.set_version_flag("--version", std::string("basintwin-server ") + BASINTWIN_VERSION);
  app.require_subcommand(1);
  basintwin::server::register_offline_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "basintwin-server: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
