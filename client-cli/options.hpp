// Global options of `basintwin` and the small parsers every command group shares (channel
// lists, run states, sweep values). Parsers throw CliError(kInvalidArgument) naming the
// option, the value and what is allowed.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "basintwin/v1/runs.pb.h"

namespace basintwin::cli {

enum class OutputFormat { kTable, kJson };

struct GlobalOptions {
  // host:port of the server; --server, else BASINTWIN_SERVER, else the default.
  std::string server = "127.0.0.1:50051";
  // File whose first line is the bearer token (--token-file or BASINTWIN_TOKEN_FILE).
  std::string token_file;
  // The token itself, from BASINTWIN_TOKEN when no --token-file is given.
  std::string token;
  // PEM file of the CA that signed the server's certificate; set: the channel uses TLS.
  std::string tls_ca;
  // Deadline of each request [s], > 0. Watches and downloads are bound by it only while
  // connecting (they may last as long as the run).
  double timeout_s = 30.0;
  // How long a watch (watch, --wait) keeps reconnecting to a server that went away [s],
  // counted from the last message heard; 0: fail at once.
  double reconnect_s = 120.0;
  OutputFormat output = OutputFormat::kTable;
};

// Where a command writes: data to out, messages and progress to err.
struct Io {
  std::ostream& out;
  std::ostream& err;
  // stderr is a terminal: live progress bar (else plain lines).
  bool err_is_terminal = false;
  // Colour on stderr: a terminal and NO_COLOR unset or empty (https://no-color.org).
  bool color = false;
};

// Io for the process: std::cout, std::cerr, isatty(2) and NO_COLOR.
Io process_io();

// Adds --server, --token-file, --tls-ca, --timeout and --output to app (they may be given
// before or after the subcommand), reading BASINTWIN_SERVER and BASINTWIN_TOKEN_FILE.
void add_global_options(CLI::App& app, GlobalOptions& options);

// After parsing: the token from --token-file (first line, whitespace trimmed) or from
// BASINTWIN_TOKEN. Throws CliError when the file cannot be read or is empty.
void resolve_token(GlobalOptions& options);

// "eta.WG1,surge" -> {"eta.WG1", "surge"}; empty items are an error.
std::vector<std::string> parse_channel_list(const std::string& option, const std::string& text);

// "queued", "running", "succeeded", "failed", "cancelled" (case-insensitive).
v1::RunState parse_run_state(const std::string& text);
std::string state_name(v1::RunState state);     // "queued", ... ("unknown" for others)
std::string kind_name(v1::BatchKind kind);      // "single", "pair", "four_phase", "sweep"
std::string source_name(v1::RunSource source);  // "simulated", "measured"

// One --sweep value: "steepness=1,1.2,1.44", "spreading=0,20" or "tp=2,2.25".
struct SweepAxis {
  enum class Parameter { kSteepness, kSpreading, kTp } parameter = Parameter::kSteepness;
  std::vector<double> values;
};
SweepAxis parse_sweep(const std::string& text);

// A decimal number; throws naming the option.
double parse_number(const std::string& option, const std::string& text);
// A positive id (run, batch); throws naming the argument.
std::int64_t parse_id(const std::string& argument, const std::string& text);
// A count >= 1 (--limit); throws naming the option.
std::int64_t parse_count(const std::string& option, const std::string& text);

}  // namespace basintwin::cli
