#include "server/grpc/status.hpp"

#include <string>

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
  return grpc::Status(to_grpc_code(error.code()), error.what());
}

grpc::Status internal_status(const char* what) {
  log_line("grpc", std::string("internal error: ") + what);
  return grpc::Status(grpc::StatusCode::INTERNAL, std::string("internal error: ") + what);
}

}  // namespace basintwin::server
