// Bearer-token authentication shared by every service of the gRPC server.
#pragma once

#include <grpcpp/grpcpp.h>

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace basintwin::server {

// True when an Authorization value (HTTP header or gRPC metadata) is the Bearer scheme in
// any case (RFC 7235: the scheme is case-insensitive), one or more spaces, then exactly
// `token`, compared in constant time.
bool bearer_matches(std::string_view authorization, std::string_view token);

// nullopt when the call may proceed: no token is configured, or the call carries metadata
// "authorization: Bearer <token>" (bearer_matches) with the configured token. Otherwise the
// UNAUTHENTICATED status to finish the call with (it never echoes what the client sent).
std::optional<grpc::Status> check_bearer(const grpc::CallbackServerContext* context,
                                         const std::optional<std::string>& token);

// The bearer token in `file`: its first line without surrounding whitespace, at least 16
// characters. Throws std::invalid_argument naming `flag` and the file otherwise.
std::string read_bearer_token_file(const std::filesystem::path& file, std::string_view flag);

}  // namespace basintwin::server
