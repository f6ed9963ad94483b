#include "tests/testing/http_client.hpp"

#include <sys/socket.h>
#include <sys/time.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

namespace basintwin::testing {

HttpReply http_request(int port, boost::beast::http::verb method, const std::string& target,
                       const std::string& body, const HttpHeaders& headers) {
  namespace asio = boost::asio;
  namespace beast = boost::beast;
  namespace http = beast::http;
  asio::io_context io;
  asio::ip::tcp::socket socket(io);
  socket.connect({asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)});
  http::request<http::string_body> req{method, target, 11};
  req.set(http::field::host, "127.0.0.1");
  if (!headers.authorization.empty()) req.set(http::field::authorization, headers.authorization);
  if (method == http::verb::post) {
    req.set(http::field::content_type, headers.content_type);
    req.body() = body;
  }
  req.prepare_payload();
  http::write(socket, req);
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(socket, buffer, res);
  beast::error_code ignored;
  socket.shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
  return {static_cast<int>(res.result_int()), res.body(),
          std::string(res[http::field::content_type])};
}

EventStream::EventStream(int port, const std::string& target) : socket_(io_) {
  namespace asio = boost::asio;
  socket_.connect({asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)});
  // Blocking reads give up after a second, so read_until can honour its limit.
  timeval timeout{1, 0};
  setsockopt(socket_.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
  const std::string head =
      "GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nAccept: text/event-stream\r\n\r\n";
  asio::write(socket_, asio::buffer(head));
}

bool EventStream::read_until(const std::function<bool(const std::string&)>& done,
                             std::chrono::seconds limit) {
  const auto give_up = std::chrono::steady_clock::now() + limit;
  while (!done(text_)) {
    if (std::chrono::steady_clock::now() > give_up) return false;
    char chunk[4096];
    const ssize_t got = ::recv(socket_.native_handle(), chunk, sizeof(chunk), 0);
    if (got == 0) return done(text_);
    if (got > 0) text_.append(chunk, static_cast<std::size_t>(got));
  }
  return true;
}

std::vector<nlohmann::json> EventStream::events(const std::string& type) const {
  std::vector<nlohmann::json> out;
  const std::string marker = "event: " + type + "\ndata: ";
  for (auto at = text_.find(marker); at != std::string::npos; at = text_.find(marker, at + 1)) {
    const auto end = text_.find("\n\n", at);
    if (end == std::string::npos) break;
    out.push_back(
        nlohmann::json::parse(text_.substr(at + marker.size(), end - at - marker.size())));
  }
  return out;
}

}  // namespace basintwin::testing
