#include "client-cli/options.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>

#include "client-cli/exit_codes.hpp"

namespace basintwin::cli {

Io process_io() {
  const char* no_color = std::getenv("NO_COLOR");
  const bool terminal = ::isatty(STDERR_FILENO) == 1;
  return Io{std::cout, std::cerr, terminal,
            terminal && (no_color == nullptr || no_color[0] == '\0')};
}

void add_global_options(CLI::App& app, GlobalOptions& options) {
  app.fallthrough();  // global options also after the subcommand: `basintwin cases --output json`
  app.add_option("--server", options.server,
                 "host:port of the BasinTwin server (env BASINTWIN_SERVER)")
      ->envname("BASINTWIN_SERVER")
      ->capture_default_str();
  app.add_option("--token-file", options.token_file,
                 "File whose first line is the bearer token (env BASINTWIN_TOKEN_FILE; "
                 "BASINTWIN_TOKEN may hold the token itself)")
      ->envname("BASINTWIN_TOKEN_FILE");
  app.add_option("--tls-ca", options.tls_ca,
                 "PEM file of the CA of the server's certificate: connect with TLS");
  app.add_option("--timeout", options.timeout_s, "Deadline of each request [s]")
      ->check(CLI::Validator(
          [](const std::string& text) -> std::string {
            // CLI11's PositiveNumber names the range [2.2e-308, 1.8e308] in full (309 digits).
            double value = 0.0;
            if (!CLI::detail::lexical_cast(text, value) || !std::isfinite(value) || value <= 0.0) {
              return text + " is not a number of seconds > 0 (e.g. 30)";
            }
            return {};
          },
          "SECONDS > 0"))
      ->capture_default_str();
  app.add_option("--reconnect", options.reconnect_s,
                 "How long watch and --wait keep reconnecting to a server that went away "
                 "(restart, crash) [s]; 0: fail at once")
      ->check(CLI::Validator(
          [](const std::string& text) -> std::string {
            double value = 0.0;
            if (!CLI::detail::lexical_cast(text, value) || !std::isfinite(value) || value < 0.0) {
              return text + " is not a number of seconds >= 0 (e.g. 120)";
            }
            return {};
          },
          "SECONDS >= 0"))
      ->capture_default_str();
  app.add_option_function<std::string>(
         "--output",
         [&options](const std::string& value) {
           options.output = value == "json" ? OutputFormat::kJson : OutputFormat::kTable;
         },
         "Output format on stdout: table or json (docs/cli.md)")
      ->check(CLI::IsMember({"table", "json"}))
      ->default_str("table");
}

namespace {

std::string trim(const std::string& text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return "";
  const auto last = text.find_last_not_of(" \t\r\n");
  return text.substr(first, last - first + 1);
}

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

}  // namespace

void resolve_token(GlobalOptions& options) {
  if (!options.token_file.empty()) {
    std::ifstream in(options.token_file);
    if (!in) throw invalid_input("--token-file", options.token_file, "cannot read the file");
    std::string line;
    std::getline(in, line);
    options.token = trim(line);
    if (options.token.empty()) {
      throw invalid_input("--token-file", options.token_file, "the first line holds no token");
    }
    return;
  }
  if (const char* token = std::getenv("BASINTWIN_TOKEN"); token != nullptr) {
    options.token = trim(token);
  }
}

std::vector<std::string> parse_channel_list(const std::string& option, const std::string& text) {
  std::vector<std::string> names;
  std::size_t begin = 0;
  while (true) {
    const auto comma = text.find(',', begin);
    const std::string item =
        trim(text.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin));
    if (item.empty()) {
      throw invalid_input(option, "\"" + text + "\"",
                          "must be channel names separated by commas, e.g. eta.WG1,surge");
    }
    names.push_back(item);
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  return names;
}

v1::RunState parse_run_state(const std::string& text) {
  const std::string name = lower(trim(text));
  if (name == "queued") return v1::RUN_STATE_QUEUED;
  if (name == "running") return v1::RUN_STATE_RUNNING;
  if (name == "succeeded") return v1::RUN_STATE_SUCCEEDED;
  if (name == "failed") return v1::RUN_STATE_FAILED;
  if (name == "cancelled") return v1::RUN_STATE_CANCELLED;
  throw invalid_input("--state", text, "must be queued, running, succeeded, failed or cancelled");
}

std::string state_name(v1::RunState state) {
  switch (state) {
    case v1::RUN_STATE_QUEUED:
      return "queued";
    case v1::RUN_STATE_RUNNING:
      return "running";
    case v1::RUN_STATE_SUCCEEDED:
      return "succeeded";
    case v1::RUN_STATE_FAILED:
      return "failed";
    case v1::RUN_STATE_CANCELLED:
      return "cancelled";
    default:
      return "unknown";
  }
}

std::string kind_name(v1::BatchKind kind) {
  switch (kind) {
    case v1::BATCH_KIND_SINGLE:
      return "single";
    case v1::BATCH_KIND_PAIR:
      return "pair";
    case v1::BATCH_KIND_FOUR_PHASE:
      return "four_phase";
    case v1::BATCH_KIND_SWEEP:
      return "sweep";
    default:
      return "unknown";
  }
}

std::string source_name(v1::RunSource source) {
  switch (source) {
    case v1::RUN_SOURCE_SIMULATED:
      return "simulated";
    case v1::RUN_SOURCE_MEASURED:
      return "measured";
    default:
      return "unknown";
  }
}

double parse_number(const std::string& option, const std::string& text) {
  const std::string item = trim(text);
  double value = 0.0;
  const auto [end, error] = std::from_chars(item.data(), item.data() + item.size(), value);
  if (item.empty() || error != std::errc() || end != item.data() + item.size() ||
      !std::isfinite(value)) {
    throw invalid_input(option, "\"" + text + "\"", "must be a finite decimal number");
  }
  return value;
}

std::int64_t parse_id(const std::string& argument, const std::string& text) {
  const std::string item = trim(text);
  std::int64_t value = 0;
  const auto [end, error] = std::from_chars(item.data(), item.data() + item.size(), value);
  if (item.empty() || error != std::errc() || end != item.data() + item.size() || value <= 0) {
    throw invalid_input(argument, "\"" + text + "\"", "must be a positive integer id");
  }
  return value;
}

std::int64_t parse_count(const std::string& option, const std::string& text) {
  const std::string item = trim(text);
  std::int64_t value = 0;
  const auto [end, error] = std::from_chars(item.data(), item.data() + item.size(), value);
  if (item.empty() || error != std::errc() || end != item.data() + item.size() || value <= 0) {
    throw invalid_input(option, "\"" + text + "\"", "must be a whole number >= 1");
  }
  return value;
}

SweepAxis parse_sweep(const std::string& text) {
  const auto equals = text.find('=');
  const std::string allowed =
      "must be steepness=F1,F2,... (factors on the focus amplitude, > 0), "
      "spreading=DEG1,DEG2,... (in [0, 90]) or tp=S1,S2,... (> 0)";
  if (equals == std::string::npos) throw invalid_input("--sweep", "\"" + text + "\"", allowed);
  const std::string key = lower(trim(text.substr(0, equals)));
  SweepAxis axis;
  if (key == "steepness") {
    axis.parameter = SweepAxis::Parameter::kSteepness;
  } else if (key == "spreading") {
    axis.parameter = SweepAxis::Parameter::kSpreading;
  } else if (key == "tp") {
    axis.parameter = SweepAxis::Parameter::kTp;
  } else {
    throw invalid_input("--sweep", "\"" + text + "\"", allowed);
  }
  const std::string list = text.substr(equals + 1);
  std::size_t begin = 0;
  while (true) {
    const auto comma = list.find(',', begin);
    const std::string item =
        list.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin);
    const double value = parse_number("--sweep " + key, item);
    const bool ok = axis.parameter == SweepAxis::Parameter::kSpreading
                        ? (value >= 0.0 && value <= 90.0)
                        : value > 0.0;
    if (!ok) throw invalid_input("--sweep", "\"" + text + "\"", allowed);
    axis.values.push_back(value);
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  return axis;
}

}  // namespace basintwin::cli
