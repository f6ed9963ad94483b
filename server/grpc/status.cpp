#include "server/grpc/status.hpp"

#include <string>

#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "server/common/log.hpp"

namespace basintwin::server {

grpc::StatusCode to_grpc_code(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidArgument:
      return grpc::StatusCode::INVALID_ARGUMENT;
    case ErrorCode::kNotFound:
      return grpc::StatusCode::NOT_FOUND;
    case ErrorCode::kFailedPrecondition:
      return grpc::StatusCode::FAILED_PRECONDITION;
    case ErrorCode::kResourceExhausted:
    case ErrorCode::kTooLarge:
      return grpc::StatusCode::RESOURCE_EXHAUSTED;
    case ErrorCode::kUnauthenticated:
      return grpc::StatusCode::UNAUTHENTICATED;
    case ErrorCode::kInternal:
      return grpc::StatusCode::INTERNAL;
  }
  return grpc::StatusCode::INTERNAL;
}

grpc::Status to_grpc_status(const ServiceError& error) {
  const grpc::StatusCode code = to_grpc_code(error.code());
  if (error.field().empty()) return grpc::Status(code, error.what());
  // The field also travels typed: google.rpc.Status with one google.rpc.BadRequest field
  // violation, in the status's binary details (the grpc-status-details-bin trailer).
  google::rpc::BadRequest bad_request;
  auto* violation = bad_request.add_field_violations();
  violation->set_field(error.field());
  violation->set_description(error.what());
  google::rpc::Status details;
  details.set_code(static_cast<int>(code));
  details.set_message(error.what());
  details.add_details()->PackFrom(bad_request);
  return grpc::Status(code, error.what(), details.SerializeAsString());
}

grpc::Status internal_status(const char* what) {
  log_line("grpc", std::string("internal error: ") + what);
  return grpc::Status(grpc::StatusCode::INTERNAL, std::string("internal error: ") + what);
}

}  // namespace basintwin::server
