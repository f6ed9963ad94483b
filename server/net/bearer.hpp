// The bearer-token rule shared by both transports (gRPC metadata and the HTTP gateway's
// Authorization header), and the token file of `serve --auth-token-file`.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace basintwin::server {

// True when an Authorization value (HTTP header or gRPC metadata) is the Bearer scheme in
// any case (RFC 7235: the scheme is case-insensitive), one or more spaces, then exactly
// `token`, compared in constant time (the time depends on the lengths only).
bool bearer_matches(std::string_view authorization, std::string_view token);

// The bearer token in `file`: its first line without surrounding whitespace, at least 16
// characters. Throws std::invalid_argument naming `flag` and the file otherwise.
std::string read_bearer_token_file(const std::filesystem::path& file, std::string_view flag);

}  // namespace basintwin::server
