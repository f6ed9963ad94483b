// Exit codes of `basintwin` and the one error type its commands throw. Every code is below
// 100 because CLI11 reserves 100 and up for its own parse errors (which the CLI reports as
// kUsage). docs/cli.md lists them; scripts may rely on them.
#pragma once

#include <stdexcept>
#include <string>

namespace basintwin::cli {

enum class ExitCode : int {
  kSuccess = 0,
  kError = 1,            // anything else: a server bug, an unsupported call, a write error
  kUsage = 2,            // a bad command line (unknown option, missing argument, ...)
  kInvalidArgument = 3,  // a bad spec, file or value (the message names the field)
  kNotFound = 4,         // an unknown run, batch, case or channel
  kUnavailable = 5,      // no server answering at the address, or the connection broke
  kRunFailed = 6,        // a watched run or batch ended FAILED (or its decomposition did)
  kRunCancelled = 7,     // a watched run or batch ended CANCELLED
  kNotReady = 8,         // results of an unfinished run or incomplete pair; cancel of an ended run
  kUnauthenticated = 9,  // missing or wrong token
  kResourceExhausted = 10,  // the server's queue is full or an upload is too large
  kTimeout = 11,            // the server did not answer within --timeout
};

constexpr int to_int(ExitCode code) { return static_cast<int>(code); }

// A failure with the sentence to print and the process exit code. Commands throw it; main
// prints "basintwin: error: <message>" on stderr and exits with the code.
class CliError : public std::runtime_error {
 public:
  CliError(ExitCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ExitCode code() const { return code_; }

 private:
  ExitCode code_;
};

// "FIELD = VALUE: REQUIREMENT", the house form of a bad-input message, as kInvalidArgument.
inline CliError invalid_input(const std::string& field, const std::string& value,
                              const std::string& requirement) {
  return CliError(ExitCode::kInvalidArgument, field + " = " + value + ": " + requirement);
}

}  // namespace basintwin::cli
