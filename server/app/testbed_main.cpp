// basintwin-server-testbed: the real `serve` command (the same code as basintwin-server
// serve) over the deterministic SineEngine and HalfSumAnalyzer of server/core/
// test_doubles.hpp, so integration tests can drive a real process over gRPC without the
// physics engine. Spectra are the shipped ones (engine/analysis through server/bridge), so
// a test can check them on the sine engine's exactly known records. No case catalogue.
// `worker` runs the same sine engine, for tests of the worker protocol.
// Built with the tests only; never installed or shipped.
#include <CLI/CLI.hpp>

#include <iostream>

#include "server/app/allocator.hpp"
#include "server/app/serve_command.hpp"
#include "server/app/worker_command.hpp"
#include "server/bridge/engine_adapter.hpp"
#include "server/core/test_doubles.hpp"

int main(int argc, char** argv) {
  basintwin::server::keep_freed_memory();
  namespace bs = basintwin::server;
  CLI::App app{"BasinTwin server test bed (tests only): serve over a deterministic sine engine"};
  app.require_subcommand(1);
  bs::register_serve_command(
      app, [] { return std::make_unique<bs::testing::SineEngine>(); },
      [] { return std::make_unique<bs::testing::HalfSumAnalyzer>(); }, {},
      [] { return std::make_unique<bs::AnalysisSeriesAnalyzer>(); });
  bs::register_worker_command(app, [] { return std::make_unique<bs::testing::SineEngine>(); });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "basintwin-server-testbed: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
