// The command groups of `basintwin`, one file each, and what they share.
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "client-cli/client.hpp"
#include "client-cli/exit_codes.hpp"
#include "client-cli/options.hpp"

namespace basintwin::cli {

// What every command gets: the parsed global options and where to write. A command's
// callback throws CliError on failure and may set `exit` (e.g. a watched run that failed).
struct Session {
  GlobalOptions options;
  Io io;
  ExitCode exit = ExitCode::kSuccess;
};

// A client for the session's server, with the token resolved.
Client connect(Session& session);

void register_case_commands(CLI::App& app, Session& session);    // cases
void register_submit_commands(CLI::App& app, Session& session);  // submit, batch
void register_run_commands(CLI::App& app, Session& session);     // runs, show, watch, cancel
void register_result_commands(CLI::App& app, Session& session);  // series, decomposition
void register_upload_commands(CLI::App& app, Session& session);  // upload, compare
// calibrate, calibrations, calibration, cancel-calibration
void register_calibration_commands(CLI::App& app, Session& session);

// A calibration spec read for a server: every {"csv": PATH} record becomes {"csv_text":
// CONTENTS} (PATH relative to spec_dir), so the server needs none of the client's files.
// Throws CliError(kInvalidArgument) naming the field of a file it cannot read.
nlohmann::json inline_calibration_files(nlohmann::json spec, const std::string& spec_dir);
void register_retention_commands(CLI::App& app, Session& session);  // delete, prune

// Follows a batch to its final state with progress on stderr, reports failed members, and
// returns the exit code of the outcome (kSuccess, kRunFailed, kRunCancelled).
ExitCode wait_for_batch(Client& client, Session& session, std::int64_t batch_id);
// The groups of a batch by index, each named by its case (a pair batch has one; the paper
// matrix eight: F11, m1F11, ...; a sweep one per combination).
struct BatchGroups {
  std::vector<std::string> cases;  // case name of group g ("" when it has no run yet)
  // "0 F11, 1 m1F11, 2 m2F11" (the first 12, then "... and N more").
  std::string listing() const;
};
// Reads the batch's runs (NOT_FOUND: kNotFound, as every call).
BatchGroups batch_groups(Client& client, std::int64_t batch_id);

// The table of `basintwin compare`: one row per channel with its unit; a round-off channel
// (ChannelComparison.negligible) shows "round-off" instead of its ratios.
void print_comparison_table(std::ostream& out, const v1::CompareRunsResponse& response);
// The exit code of a final run or batch state.
ExitCode outcome_code(v1::RunState state);

// The whole CLI: parses argv, runs the command, maps every failure to a message on
// session.io.err and an exit code (ExitCode, all below 100).
int run_cli(int argc, const char* const* argv, Io io);

}  // namespace basintwin::cli
