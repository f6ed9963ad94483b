// The loopback-unless-token rule of both listeners: only loopback hosts may listen without
// a token (docs/server.md, "Authentication").
#include "server/net/listen_address.hpp"

#include <gtest/gtest.h>

namespace basintwin::server {
namespace {

TEST(ListenAddress, LoopbackHostsAreLoopback) {
  for (const char* listen : {"127.0.0.1:50051", "127.1.2.3:0", "localhost:8080", "[::1]:50051",
                             "ipv4:127.0.0.1:50051", "ipv6:[::1]:50051"}) {
    EXPECT_TRUE(is_loopback_listen_address(listen)) << listen;
  }
}

TEST(ListenAddress, EverythingElseIsNot) {
  for (const char* listen : {"0.0.0.0:50051", "[::]:50051", "10.0.0.1:80", "example.org:443",
                             "128.0.0.1:50051", "localhost.example.org:80", ":50051"}) {
    EXPECT_FALSE(is_loopback_listen_address(listen)) << listen;
  }
}

}  // namespace
}  // namespace basintwin::server
