// The service's one error type. Every failure the core reports to a client is a
// ServiceError with a code and a message naming the field, its value and what is allowed;
// the transports map the code to their status in one place each (server/grpc/status.hpp).
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace basintwin::server {

enum class ErrorCode {
  kInvalidArgument,     // a bad request: spec, page token, phase list, upload contents
  kNotFound,            // an unknown run, batch or channel id
  kFailedPrecondition,  // results of an unfinished run, decomposition of an incomplete pair
  kResourceExhausted,   // the queue is full
  kTooLarge,            // an upload is too large (RESOURCE_EXHAUSTED over gRPC, 413 over HTTP)
  kUnauthenticated,     // missing or wrong token (transports only)
  kInternal,            // a bug or a storage failure; never the client's fault
};

std::string_view to_string(ErrorCode code);

class ServiceError : public std::runtime_error {
 public:
  // `field` names the request or spec field at fault when there is one: a request field by
  // its proto name ("page_size", "phases_deg", "run_id") or a spec field by the dotted path
  // the case parser uses ("wave.tp"); empty otherwise. Transports that can (the HTTP
  // gateway) return it beside the message, so a form can show the message at its input.
  ServiceError(ErrorCode code, const std::string& message, std::string field = {})
      : std::runtime_error(message), code_(code), field_(std::move(field)) {}
  ErrorCode code() const { return code_; }
  const std::string& field() const { return field_; }

 private:
  ErrorCode code_;
  std::string field_;
};

// "FIELD = VALUE: REQUIREMENT", e.g. "phase_deg = 400: must be in [0, 360)"; field() is
// FIELD.
ServiceError invalid_argument(std::string_view field, std::string_view value,
                              std::string_view requirement);
ServiceError not_found(std::string_view what, long long id);
ServiceError failed_precondition(const std::string& message);
ServiceError resource_exhausted(const std::string& message);
ServiceError too_large(const std::string& message, std::string field = {});
ServiceError internal_error(const std::string& message);

// A number as it appears in messages: shortest round-trip form ("0.1", "400", "nan").
std::string format_number(double value);

}  // namespace basintwin::server
