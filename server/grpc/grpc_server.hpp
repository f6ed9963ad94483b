// The gRPC server of basintwin-server: the Runs and WorkerService services (CaseCatalog
// when given a catalogue), gRPC health checking and server reflection, message size
// limits, and the loopback-unless-token rule.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "server/core/service.hpp"
#include "server/net/tls.hpp"

namespace grpc {
class Server;
}

namespace basintwin::server {

class RunsService;
class WorkerService;
class CatalogService;
class CatalogSource;
class CalibrationsService;
class Calibrations;

struct GrpcServerOptions {
  // host:port to listen on; port 0 picks a free port (see GrpcServer::port()).
  std::string listen = "127.0.0.1:50051";
  // With a token every call needs "authorization: Bearer <token>". Without one the server
  // refuses to listen on anything but loopback.
  std::optional<std::string> auth_token;
  // Largest message either way [bytes]. Series and uploads are chunked far below it.
  int max_message_bytes = 16 * 1024 * 1024;
  // Threads running the core calls of requests.
  int request_threads = 2;
  // The case catalogue to serve as basintwin.v1.CaseCatalog (not owned; none: not served).
  const CatalogSource* catalog = nullptr;
  // TLS (grpc::SslServerCredentials with this certificate and key; no client
  // certificates); none: plaintext.
  std::optional<TlsFiles> tls;
  // The calibration jobs to serve as basintwin.v1.Calibrations (not owned; none: not served).
  Calibrations* calibrations = nullptr;
};

class GrpcServer {
 public:
  // Builds and starts the server. Throws std::invalid_argument for a non-loopback address
  // without a token, std::runtime_error when the address cannot be bound.
  GrpcServer(ServiceCore& core, GrpcServerOptions options);
  ~GrpcServer();
  GrpcServer(const GrpcServer&) = delete;
  GrpcServer& operator=(const GrpcServer&) = delete;

  // The bound port (useful with port 0).
  int port() const { return port_; }
  // Stops accepting calls, lets calls in flight finish until the deadline, then cancels
  // them (open watch streams end). Idempotent.
  void shutdown(std::chrono::milliseconds grace);

 private:
  std::unique_ptr<RunsService> service_;
  std::unique_ptr<WorkerService> worker_service_;
  std::unique_ptr<CatalogService> catalog_service_;
  std::unique_ptr<CalibrationsService> calibrations_service_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
  bool stopped_ = false;
};

}  // namespace basintwin::server
