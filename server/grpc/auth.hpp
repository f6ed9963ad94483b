// Bearer-token authentication shared by every service of the gRPC server.
#pragma once

#include <grpcpp/grpcpp.h>

#include <optional>
#include <string>

namespace basintwin::server {

// nullopt when the call may proceed: no token is configured, or the call carries metadata
// "authorization: Bearer <token>" with the configured token. Otherwise the UNAUTHENTICATED
// status to finish the call with (it never echoes what the client sent).
std::optional<grpc::Status> check_bearer(const grpc::CallbackServerContext* context,
                                         const std::optional<std::string>& token);

}  // namespace basintwin::server
