// HTTP/1.1 clients for the tests that drive the server's HTTP gateway on loopback: a
// one-shot request (Boost.Beast's synchronous client: one request on a fresh connection, the
// reply read whole), and an open server-sent-event stream read incrementally.
#pragma once

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/http/verb.hpp>
#include <chrono>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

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

// `GET target` (an /api/v1/events stream) on its own connection to 127.0.0.1:port, read as it
// arrives: the response's header and every event, as text.
class EventStream {
 public:
  EventStream(int port, const std::string& target);
  // Reads until `done(text so far)` or `limit`; returns whether done (also when the server
  // closed the stream and the text is done).
  bool read_until(const std::function<bool(const std::string&)>& done,
                  std::chrono::seconds limit = std::chrono::seconds(60));
  const std::string& text() const { return text_; }
  // The data of every complete event of `type`, parsed, in order.
  std::vector<nlohmann::json> events(const std::string& type) const;

 private:
  boost::asio::io_context io_;
  boost::asio::ip::tcp::socket socket_;
  std::string text_;
};

}  // namespace basintwin::testing
