// A one-shot HTTP/1.1 client for the tests that drive the server's HTTP gateway on loopback
// (Boost.Beast's synchronous client): one request on a fresh connection, the reply read
// whole.
#pragma once

#include <boost/beast/http/verb.hpp>
#include <nlohmann/json.hpp>

#include <string>

namespace basintwin::testing {

struct HttpReply {
  int status = 0;
  std::string body;
  std::string content_type;
  nlohmann::json parsed() const { return nlohmann::json::parse(body); }
};

struct HttpHeaders {
  std::string authorization;                      // sent when not empty ("Bearer TOKEN")
  std::string content_type = "application/json";  // of a POST body
};

// Sends method target to 127.0.0.1:port; a POST carries body with headers.content_type.
HttpReply http_request(int port, boost::beast::http::verb method, const std::string& target,
                       const std::string& body = "", const HttpHeaders& headers = {});

}  // namespace basintwin::testing
