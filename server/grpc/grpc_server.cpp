#include "server/grpc/grpc_server.hpp"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/security/server_credentials.h>
#include <grpcpp/server.h>
#include <grpcpp/server_builder.h>

#include <stdexcept>

#include "server/grpc/calibrations_service.hpp"
#include "server/grpc/catalog_service.hpp"
#include "server/grpc/runs_service.hpp"
#include "server/grpc/worker_service.hpp"
#include "server/net/listen_address.hpp"

namespace basintwin::server {

GrpcServer::GrpcServer(ServiceCore& core, GrpcServerOptions options) {
  if (!options.auth_token && !is_loopback_listen_address(options.listen)) {
    throw std::invalid_argument("grpc-listen = " + options.listen +
                                ": listening beyond loopback needs --auth-token-file");
  }
  service_ = std::make_unique<RunsService>(
      core, RunsServiceOptions{options.request_threads, options.auth_token});
  worker_service_ = std::make_unique<WorkerService>(
      core, WorkerServiceOptions{options.request_threads, options.auth_token});
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  std::shared_ptr<grpc::ServerCredentials> credentials = grpc::InsecureServerCredentials();
  if (options.tls) {
    grpc::SslServerCredentialsOptions ssl;
    ssl.pem_key_cert_pairs.push_back({options.tls->key_pem, options.tls->cert_pem});
    credentials = grpc::SslServerCredentials(ssl);
  }
  // gRPC sets SO_REUSEPORT by default: a second server on the same port would then share
  // it, and calls (a worker's included) would be split between two databases. One port,
  // one server: the second one fails to start.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.AddListeningPort(options.listen, credentials, &port_);
  builder.SetMaxReceiveMessageSize(options.max_message_bytes);
  builder.SetMaxSendMessageSize(options.max_message_bytes);
  builder.RegisterService(service_.get());
  builder.RegisterService(worker_service_.get());
  if (options.catalog != nullptr) {
    catalog_service_ = std::make_unique<CatalogService>(*options.catalog, options.auth_token);
    builder.RegisterService(catalog_service_.get());
  }
  if (options.calibrations != nullptr) {
    calibrations_service_ = std::make_unique<CalibrationsService>(
        *options.calibrations, options.auth_token, options.request_threads);
    builder.RegisterService(calibrations_service_.get());
  }
  server_ = builder.BuildAndStart();
  if (!server_ || port_ == 0) {
    throw std::runtime_error("grpc-listen = " + options.listen +
                             ": cannot listen there (in use, or not an address of this host)");
  }
  server_->GetHealthCheckService()->SetServingStatus(true);
}

GrpcServer::~GrpcServer() { shutdown(std::chrono::milliseconds(0)); }

void GrpcServer::shutdown(std::chrono::milliseconds grace) {
  if (stopped_) return;
  stopped_ = true;
  if (server_) {
    server_->GetHealthCheckService()->SetServingStatus(false);
    server_->Shutdown(std::chrono::system_clock::now() + grace);
    server_->Wait();
  }
  if (service_) service_->stop();
  if (worker_service_) worker_service_->stop();
  if (calibrations_service_) calibrations_service_->stop();
}

}  // namespace basintwin::server
