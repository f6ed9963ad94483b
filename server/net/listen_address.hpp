// The loopback-unless-token rule of both listeners (`--grpc-listen`, `--http-listen`).
#pragma once

#include <string>

namespace basintwin::server {

// True for 127.0.0.0/8, localhost and [::1] listen addresses (host:port, with gRPC's
// ipv4:/ipv6: prefixes accepted).
bool is_loopback_listen_address(const std::string& listen);

}  // namespace basintwin::server
