#include "client-cli/status.hpp"

#include <cstdio>

#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace basintwin::cli {

ExitCode exit_code_of(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return ExitCode::kSuccess;
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::OUT_OF_RANGE:
      return ExitCode::kInvalidArgument;
    case grpc::StatusCode::NOT_FOUND:
      return ExitCode::kNotFound;
    case grpc::StatusCode::UNAVAILABLE:
      return ExitCode::kUnavailable;
    case grpc::StatusCode::FAILED_PRECONDITION:
      return ExitCode::kNotReady;
    case grpc::StatusCode::UNAUTHENTICATED:
    case grpc::StatusCode::PERMISSION_DENIED:
      return ExitCode::kUnauthenticated;
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return ExitCode::kResourceExhausted;
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return ExitCode::kTimeout;
    case grpc::StatusCode::CANCELLED:
      // A call the server ended (it cancels open streams when it shuts down), not a run
      // that was cancelled.
      return ExitCode::kUnavailable;
    default:
      return ExitCode::kError;
  }
}

namespace {

std::string seconds(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

// The server's message with a trailing period, so that it reads as a sentence.
std::string sentence(std::string text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  if (!text.empty() && text.back() != '.') text += '.';
  return text;
}

}  // namespace

std::string field_of(const grpc::Status& status) {
  if (status.error_details().empty()) return "";
  google::rpc::Status details;
  if (!details.ParseFromString(status.error_details())) return "";
  for (const auto& detail : details.details()) {
    google::rpc::BadRequest bad_request;
    if (detail.UnpackTo(&bad_request) && bad_request.field_violations_size() > 0) {
      return bad_request.field_violations(0).field();
    }
  }
  return "";
}

StatusReport describe_status(const grpc::Status& status, std::string_view server, double timeout_s,
                             std::string_view what) {
  const ExitCode code = exit_code_of(status.error_code());
  const std::string where(server);
  const std::string doing(what);
  switch (status.error_code()) {
    case grpc::StatusCode::OK:
      return {code, ""};
    case grpc::StatusCode::UNAVAILABLE: {
      // gRPC says "failed to connect to all addresses; last error: ..." and the like; the
      // user needs to know only that nothing answers there and what to do about it.
      const std::string& detail = status.error_message();
      if (detail.find("ssl") != std::string::npos || detail.find("SSL") != std::string::npos ||
          detail.find("handshake") != std::string::npos) {
        return {code, "the TLS handshake with " + where +
                          " failed (check --tls-ca and that the server speaks TLS)."};
      }
      if (detail.find("connect") == std::string::npos && detail.find("DNS") == std::string::npos &&
          !detail.empty() && detail.find("Socket closed") == std::string::npos) {
        return {code, "the server at " + where + " became unavailable while " + doing + ": " +
                          sentence(detail)};
      }
      return {code, "no BasinTwin server is answering at " + where +
                        " (start one with `basintwin-server serve`, or point --server or "
                        "BASINTWIN_SERVER at a running one)."};
    }
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return {code, "the server at " + where + " did not answer within " + seconds(timeout_s) +
                        " s while " + doing + " (raise --timeout for slow links)."};
    case grpc::StatusCode::UNAUTHENTICATED:
    case grpc::StatusCode::PERMISSION_DENIED:
      return {code, "the server at " + where +
                        " refused the call: it needs a valid token (--token-file FILE or "
                        "BASINTWIN_TOKEN)."};
    case grpc::StatusCode::UNIMPLEMENTED:
      return {code, "the server at " + where + " does not offer " + doing +
                        " (it may be older than this CLI)."};
    case grpc::StatusCode::INTERNAL:
    case grpc::StatusCode::UNKNOWN:
    case grpc::StatusCode::DATA_LOSS:
      return {code, "the server failed while " + doing + ": " + sentence(status.error_message())};
    case grpc::StatusCode::CANCELLED:
      return {code, "the server at " + where + " ended the call while " + doing +
                        " (it may be shutting down)."};
    default: {
      // INVALID_ARGUMENT, NOT_FOUND, FAILED_PRECONDITION, RESOURCE_EXHAUSTED: the server's
      // message names the field, the value and what is allowed; the typed field is added
      // only where the message does not already name it.
      std::string field = field_of(status);
      std::string message = sentence(status.error_message());
      if (!field.empty() && status.error_message().find(field) == std::string::npos) {
        message += " (field: " + field + ")";
      }
      return {code, std::move(message), std::move(field)};
    }
  }
}

}  // namespace basintwin::cli
