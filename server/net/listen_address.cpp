#include "server/net/listen_address.hpp"

namespace basintwin::server {

bool is_loopback_listen_address(const std::string& listen) {
  const auto colon = listen.rfind(':');
  const std::string host = colon == std::string::npos ? listen : listen.substr(0, colon);
  return host.starts_with("127.") || host == "localhost" || host == "[::1]" ||
         host == "ipv4:127.0.0.1" || host == "ipv6:[::1]";
}

}  // namespace basintwin::server
