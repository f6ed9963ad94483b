// Bearer-token authentication of every service of the gRPC server (the rule itself is
// server/net/bearer.hpp, shared with the HTTP gateway).
#pragma once

#include <grpcpp/grpcpp.h>

#include <optional>
#include <string>

namespace basintwin::server {

// nullopt when the call may proceed: no token is configured, or the call carries metadata
// "authorization: Bearer <token>" (bearer_matches) with the configured token. Otherwise the
// UNAUTHENTICATED status to finish the call with (it never echoes what the client sent).
std::optional<grpc::Status> check_bearer(const grpc::CallbackServerContext* context,
                                         const std::optional<std::string>& token);

}  // namespace basintwin::server
