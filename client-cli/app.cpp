// `basintwin`: argument parsing, the command groups, and the one place where failures
// become an exit code.
#include <exception>
#include <ostream>

#include "client-cli/commands.hpp"

#ifndef BASINTWIN_VERSION
#define BASINTWIN_VERSION "unknown"
#endif

namespace basintwin::cli {

Client connect(Session& session) {
  resolve_token(session.options);
  Client client(session.options);
  std::ostream& err = session.io.err;
  client.set_notice([&err](const std::string& line) { err << line << "\n" << std::flush; });
  return client;
}

ExitCode outcome_code(v1::RunState state) {
  switch (state) {
    case v1::RUN_STATE_SUCCEEDED:
      return ExitCode::kSuccess;
    case v1::RUN_STATE_FAILED:
      return ExitCode::kRunFailed;
    case v1::RUN_STATE_CANCELLED:
      return ExitCode::kRunCancelled;
    default:
      // The stream ended before a final state (the server is draining).
      return ExitCode::kUnavailable;
  }
}

int run_cli(int argc, const char* const* argv, Io io) {
  Session session{GlobalOptions{}, io, ExitCode::kSuccess};
  CLI::App app{
      "basintwin: the remote CLI of a BasinTwin server. Submit focused-wave runs and paired\n"
      "crest/trough batches, follow them, and download time series and harmonic\n"
      "decompositions. Data goes to stdout, messages and progress to stderr."};
  app.name("basintwin");
  app.set_version_flag("--version", std::string("basintwin ") + BASINTWIN_VERSION);
  app.require_subcommand(1);
  app.footer(
      "Examples:\n"
      "  basintwin cases\n"
      "  basintwin submit F14 --paired --wait\n"
      "  basintwin decomposition 1 --summary\n"
      "  basintwin --server host:50051 --token-file ~/.basintwin-token runs --state running\n"
      "Exit codes: 0 ok, 2 usage, 3 invalid argument, 4 not found, 5 server unavailable,\n"
      "6 run failed, 7 cancelled, 8 not ready, 9 unauthenticated, 10 resource exhausted,\n"
      "11 timeout, 1 other errors (docs/cli.md).");
  add_global_options(app, session.options);
  register_case_commands(app, session);
  register_submit_commands(app, session);
  register_run_commands(app, session);
  register_result_commands(app, session);
  register_upload_commands(app, session);
  register_calibration_commands(app, session);
  register_retention_commands(app, session);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version are successes, printed by CLI11 on stdout.
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success))
      return app.exit(e, io.out, io.err);
    // Every other parse error is a usage error, on the one error line every failure uses
    // (CLI11's own codes start at 100, which the CLI does not use).
    io.err << "basintwin: error: " << e.what() << "\n"
           << "Run 'basintwin --help' (or 'basintwin COMMAND --help') for the usage.\n";
    return to_int(ExitCode::kUsage);
  } catch (const CliError& e) {
    io.err << "basintwin: error: " << e.what() << "\n";
    return to_int(e.code());
  } catch (const std::exception& e) {
    io.err << "basintwin: error: " << e.what() << "\n";
    return to_int(ExitCode::kError);
  }
  return to_int(session.exit);
}

}  // namespace basintwin::cli
