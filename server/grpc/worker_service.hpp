// basintwin.v1.WorkerService (proto/basintwin/v1/worker.proto) over the service core's
// lease calls (ServiceCore::lease_run, renew_lease, stage_channels, complete_leased,
// fail_leased), with gRPC's callback API as RunsService: each handler checks the token,
// converts the request, runs the core call on a small request pool and finishes with the
// status from status_of(). UploadChannels is a read reactor that checks every chunk as it
// arrives (sizes, order, the upload limit) and stages the channels once the stream ends.
#pragma once

#include <boost/asio/thread_pool.hpp>
#include <optional>
#include <string>

#include "basintwin/v1/worker.grpc.pb.h"
#include "server/core/service.hpp"

namespace basintwin::server {

// Most samples in one ChannelUploadChunk.
inline constexpr int kMaxUploadChunkSamples = 65536;

struct WorkerServiceOptions {
  int request_threads = 2;
  // With a token, every call needs metadata "authorization: Bearer <token>".
  std::optional<std::string> auth_token;
};

class WorkerService final : public v1::WorkerService::CallbackService {
 public:
  WorkerService(ServiceCore& core, WorkerServiceOptions options);
  ~WorkerService() override;

  // Finishes calls still waiting for the request pool; call after the gRPC server stopped.
  void stop();

  grpc::ServerUnaryReactor* LeaseRun(grpc::CallbackServerContext* context,
                                     const v1::LeaseRunRequest* request,
                                     v1::LeaseRunResponse* response) override;
  grpc::ServerUnaryReactor* RenewLease(grpc::CallbackServerContext* context,
                                       const v1::RenewLeaseRequest* request,
                                       v1::LeaseStatusResponse* response) override;
  grpc::ServerUnaryReactor* ReportProgress(grpc::CallbackServerContext* context,
                                           const v1::ReportProgressRequest* request,
                                           v1::LeaseStatusResponse* response) override;
  grpc::ServerReadReactor<v1::ChannelUploadChunk>* UploadChannels(
      grpc::CallbackServerContext* context, v1::UploadChannelsResponse* response) override;
  grpc::ServerUnaryReactor* CompleteRun(grpc::CallbackServerContext* context,
                                        const v1::CompleteRunRequest* request,
                                        v1::CompleteRunResponse* response) override;
  grpc::ServerUnaryReactor* FailRun(grpc::CallbackServerContext* context,
                                    const v1::FailRunRequest* request,
                                    v1::FailRunResponse* response) override;

 private:
  template <typename Work>
  grpc::ServerUnaryReactor* unary(grpc::CallbackServerContext* context, Work work);

  ServiceCore& core_;
  WorkerServiceOptions options_;
  boost::asio::thread_pool pool_;
};

}  // namespace basintwin::server
