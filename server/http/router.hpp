// The HTTP gateway's JSON API as a class of its own, apart from the connections (sessions,
// the event stream, TLS: server/http/http_server.cpp): the bearer check, the routes, the
// query-parameter rules, the handlers over the core (ServiceCore, the catalogue, the
// calibrations) and the mapping of what they throw to an HTTP status and the error body
// {"code": "...", "message": "...", "field": "..."} (field only when the error names one;
// docs/server.md, "The HTTP API"). It opens no socket, so it is unit-tested over the core's
// test doubles (router_test.cpp).
#pragma once

#include <boost/beast/http/verb.hpp>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/core/calibrations.hpp"
#include "server/core/catalog_source.hpp"
#include "server/core/errors.hpp"
#include "server/core/service.hpp"

namespace google::protobuf {
class Message;
}

namespace basintwin::server {

// The one mapping from the core's error codes to HTTP statuses.
int http_status_of(ErrorCode code);

// A request's query parameters, URL-decoded, by name.
using Query = std::map<std::string, std::string>;

// A request target split into its URL-decoded path and its query.
struct HttpTarget {
  std::string path;
  Query query;
};
HttpTarget parse_target(std::string_view target);

struct HttpReply {
  int status = 200;
  std::string body;
  std::string content_type = "application/json";
};

struct RouterOptions {
  // With a token every request under /api/ needs "Authorization: Bearer <token>".
  std::optional<std::string> auth_token;
  // The dashboard's built files, served for paths outside /api/.
  std::filesystem::path static_dir = "web-dashboard/dist";
  // The case catalogue behind /api/v1/cases (not owned; none: those paths are 404).
  const CatalogSource* catalog = nullptr;
  // The calibration jobs behind /api/v1/calibrations (not owned; none: those paths are 404).
  Calibrations* calibrations = nullptr;
};

class Router {
 public:
  Router(ServiceCore& core, RouterOptions options);
  ~Router();
  Router(const Router&) = delete;
  Router& operator=(const Router&) = delete;

  // The 401 reply for a path under /api/ when the server has a token and the Authorization
  // header's value does not carry it (the comparison is constant-time: server/net/bearer);
  // std::nullopt when the request may go on.
  std::optional<HttpReply> refuse(const std::string& path, std::string_view authorization) const;

  // The answer to one request, the event stream (/api/v1/events) excepted: the route's
  // reply, or the error reply of whatever it threw (a ServiceError by its code, anything
  // else 500 INTERNAL, logged). Never throws. Calls the core: run it off the io thread.
  HttpReply answer(boost::beast::http::verb method, const std::string& path, const Query& query,
                   const std::string& body);

  // The reply of an error: its status (http_status_of), and the JSON error body.
  static HttpReply error_reply(const ServiceError& error);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// {"code": CODE, "message": MESSAGE, "field": FIELD} (field only when not empty).
std::string error_body(std::string_view code, const std::string& message, const std::string& field);

// Pieces the event stream shares with the routes: the JSON mapping as every response prints
// it (lowerCamelCase, every field, int64 as strings), a comma list (empty items dropped), a
// positive id naming its field when it is not one, the refusal of a query parameter the
// path does not take (naming it and the ones it takes), and a parameter's value (absent when
// empty).
std::string message_json(const google::protobuf::Message& message);
std::vector<std::string> split_list(const std::string& text, char separator);
std::int64_t parse_query_id(std::string_view field, const std::string& text);
void allow_only_parameters(const Query& query, std::initializer_list<std::string_view> allowed);
std::optional<std::string> query_value(const Query& query, const std::string& name);

}  // namespace basintwin::server
