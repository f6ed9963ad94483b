// The one place where domain errors become gRPC status codes (docs/server.md).
#pragma once

#include <grpcpp/support/status.h>

#include "server/core/errors.hpp"

namespace basintwin::server {

grpc::StatusCode to_grpc_code(ErrorCode code);
// The error's code and message; when the error names a field, also a google.rpc.Status with
// one google.rpc.BadRequest field violation (field, message) as the status's error details.
grpc::Status to_grpc_status(const ServiceError& error);

// Runs work and turns whatever it throws into a status: a ServiceError by its code,
// anything else INTERNAL (and logged: it is a bug, not the client's fault). Nothing
// escapes, so a handler never throws into gRPC.
template <typename Work>
grpc::Status status_of(Work&& work);

grpc::Status internal_status(const char* what);

template <typename Work>
grpc::Status status_of(Work&& work) {
  try {
    work();
    return grpc::Status::OK;
  } catch (const ServiceError& e) {
    return to_grpc_status(e);
  } catch (const std::exception& e) {
    return internal_status(e.what());
  } catch (...) {
    return internal_status("unknown exception");
  }
}

}  // namespace basintwin::server
