// The one place where a gRPC status becomes a sentence for a person and an exit code.
// gRPC internals (resolver messages, subchannel errors) never reach the user: a server that
// is not running is one clear sentence and kUnavailable.
#pragma once

#include <grpcpp/support/status.h>

#include <string>
#include <string_view>
#include <utility>

#include "client-cli/exit_codes.hpp"

namespace basintwin::cli {

struct StatusReport {
  StatusReport() = default;
  StatusReport(ExitCode code_in, std::string message_in, std::string field_in = {})
      : code(code_in), message(std::move(message_in)), field(std::move(field_in)) {}

  ExitCode code = ExitCode::kSuccess;
  std::string message;  // one sentence, no trailing newline; empty for OK
  // The field the server named in the status's typed details (google.rpc.BadRequest);
  // empty when it named none.
  std::string field;
};

// The first field violation of the google.rpc.Status in a status's binary details; empty
// when there are none (an older server, or an error about no one field).
std::string field_of(const grpc::Status& status);

// `server` is the address the CLI dialled (for the sentence); `timeout_s` the deadline it
// gave [s]; `what` says what the call was for ("listing runs"), used where the server's own
// message says nothing of it.
StatusReport describe_status(const grpc::Status& status, std::string_view server, double timeout_s,
                             std::string_view what);

// The exit code alone.
ExitCode exit_code_of(grpc::StatusCode code);

}  // namespace basintwin::cli
