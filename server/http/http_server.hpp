// The HTTP/1.1 gateway of basintwin-server (Boost.Beast): a JSON API over the same
// ServiceCore as the gRPC transport, server-sent events of run and batch updates, and the
// dashboard's static files. Bodies and responses are protobuf's JSON mapping of the same
// basintwin.v1 messages, built with the same convert functions (server/api/convert.hpp),
// so the two transports cannot disagree. The routes, the token check and the error mapping
// are the Router (router.hpp); this file holds the connections, the event stream and TLS.
//
// One thread runs the io_context: it accepts, parses and writes; the core calls of requests
// run on a small pool and post their answer back, so a long request (spectra of many parts,
// a large upload) does not hold up the others or the event streams. Watch callbacks only
// post to the io thread, so they never block on the network. With a
// certificate (serve --tls-cert/--tls-key) it speaks HTTPS only (TLS 1.2 and later).
#pragma once

#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "server/core/calibrations.hpp"
#include "server/core/catalog_source.hpp"
#include "server/core/errors.hpp"
#include "server/core/service.hpp"
#include "server/http/router.hpp"
#include "server/net/tls.hpp"

namespace basintwin::server {

struct HttpServerOptions {
  // host:port to listen on; port 0 picks a free port (see HttpServer::port()).
  std::string listen = "127.0.0.1:8080";
  // With a token every request needs "Authorization: Bearer <token>". Without one the
  // server refuses to listen on anything but loopback.
  std::optional<std::string> auth_token;
  // The dashboard's built files; served under / when the directory exists.
  std::filesystem::path static_dir = "web-dashboard/dist";
  // Largest request body [bytes].
  std::size_t max_body_bytes = 16 * 1024 * 1024;
  // The case catalogue behind /api/v1/cases (not owned; none: those paths are 404).
  const CatalogSource* catalog = nullptr;
  // An event stream sends the SSE comment ": keepalive" this often.
  std::chrono::milliseconds keepalive_interval = std::chrono::seconds(15);
  // Most runs and batches with an unsent event per stream; a stream further behind closes.
  std::size_t max_pending_events = 4096;
  // Threads that run the core calls of requests (the io thread only parses and writes).
  int request_threads = 2;
  // HTTPS with this certificate and key (checked by load_tls_files); none: plain HTTP.
  std::optional<TlsFiles> tls;
  // The calibration jobs behind /api/v1/calibrations (not owned; none: those paths are 404).
  Calibrations* calibrations = nullptr;
};

class HttpServer {
 public:
  // Binds and starts serving on its own thread. Throws std::invalid_argument for a bad or
  // non-loopback address without a token, std::runtime_error when it cannot be bound.
  HttpServer(ServiceCore& core, HttpServerOptions options);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // The bound port (useful with port 0).
  int port() const;
  // Stops accepting, ends the event streams and closes every connection. Idempotent.
  void shutdown();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace basintwin::server
