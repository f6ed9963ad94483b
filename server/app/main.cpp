// basintwin-server: the BasinTwin service and its offline tools in one binary.
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>
#include <memory>

#include "engine/cases/catalog.hpp"
#include "server/app/allocator.hpp"
#include "server/app/serve_command.hpp"
#include "server/app/worker_command.hpp"
#include "server/bridge/calibration_engine.hpp"
#include "server/bridge/engine_adapter.hpp"
#include "server/offline/commands.hpp"

#ifndef BASINTWIN_VERSION
#define BASINTWIN_VERSION "unknown"
#endif

int main(int argc, char** argv) {
  basintwin::server::keep_freed_memory();
  CLI::App app{
      "BasinTwin server: focused-wave harmonic-separation campaigns as a service.\n"
      "Offline tools run the engine and the analysis without a server."};
  app.set_version_flag("--version", std::string("basintwin-server ") + BASINTWIN_VERSION);
  app.require_subcommand(1);
  namespace bs = basintwin::server;
  const auto& catalog = basintwin::cases::Catalog::builtin();
  bs::register_serve_command(
      app, [&] { return std::make_unique<bs::CaseEngine>(catalog); },
      [] { return std::make_unique<bs::HarmonicAnalyzer>(); },
      [&] { return std::make_unique<bs::EngineCatalogSource>(catalog); },
      [] { return std::make_unique<bs::AnalysisSeriesAnalyzer>(); },
      [](const std::filesystem::path& floaters, const std::filesystem::path& saved) {
        return std::make_unique<bs::FitEngine>(floaters, saved);
      });
  bs::register_worker_command(app, [&] { return std::make_unique<bs::CaseEngine>(catalog); });
  bs::register_offline_commands(app);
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
