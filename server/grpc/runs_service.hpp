// basintwin.v1.Runs over the service core, with gRPC's callback API. Handlers never block
// a gRPC thread: each converts its request, hands the core call to a small request pool,
// and finishes with the status from status_of() (server/grpc/status.hpp). Streams are
// reactors fed by core subscriptions (watch) or by chunks read on the request pool. The two
// series streams are raw methods: their chunks are written as wire bytes around the stored
// samples (server/api/series_wire.hpp), which a client reads as ordinary SeriesChunks.
#pragma once

#include <boost/asio/thread_pool.hpp>
#include <memory>
#include <optional>
#include <string>

#include "basintwin/v1/runs.grpc.pb.h"
#include "server/core/service.hpp"

namespace basintwin::server {

class SampleBufferPool;

struct RunsServiceOptions {
  // Threads that run the core calls of requests (short: database reads and writes).
  int request_threads = 2;
  // With a token, every call needs metadata "authorization: Bearer <token>".
  std::optional<std::string> auth_token;
};

// StreamSeries and StreamDecomposition take and send serialised messages (ByteBuffer);
// every other method is typed.
using RunsServiceBase = v1::Runs::WithRawCallbackMethod_StreamSeries<
    v1::Runs::WithRawCallbackMethod_StreamDecomposition<v1::Runs::CallbackService>>;

class RunsService final : public RunsServiceBase {
 public:
  RunsService(ServiceCore& core, RunsServiceOptions options);
  ~RunsService() override;

  // Finishes calls still waiting for the request pool; call after the gRPC server stopped.
  void stop();

  grpc::ServerUnaryReactor* SubmitRun(grpc::CallbackServerContext* context,
                                      const v1::SubmitRunRequest* request,
                                      v1::SubmitResponse* response) override;
  grpc::ServerUnaryReactor* SubmitPair(grpc::CallbackServerContext* context,
                                       const v1::SubmitPairRequest* request,
                                       v1::SubmitResponse* response) override;
  grpc::ServerUnaryReactor* SubmitSweep(grpc::CallbackServerContext* context,
                                        const v1::SubmitSweepRequest* request,
                                        v1::SubmitResponse* response) override;
  grpc::ServerUnaryReactor* GetRun(grpc::CallbackServerContext* context,
                                   const v1::GetRunRequest* request, v1::Run* response) override;
  grpc::ServerUnaryReactor* ListRuns(grpc::CallbackServerContext* context,
                                     const v1::ListRunsRequest* request,
                                     v1::ListRunsResponse* response) override;
  grpc::ServerUnaryReactor* GetBatch(grpc::CallbackServerContext* context,
                                     const v1::GetBatchRequest* request,
                                     v1::Batch* response) override;
  grpc::ServerUnaryReactor* ListBatches(grpc::CallbackServerContext* context,
                                        const v1::ListBatchesRequest* request,
                                        v1::ListBatchesResponse* response) override;
  grpc::ServerWriteReactor<v1::Run>* WatchRun(grpc::CallbackServerContext* context,
                                              const v1::WatchRunRequest* request) override;
  grpc::ServerWriteReactor<v1::Batch>* WatchBatch(grpc::CallbackServerContext* context,
                                                  const v1::WatchBatchRequest* request) override;
  grpc::ServerUnaryReactor* CancelRun(grpc::CallbackServerContext* context,
                                      const v1::CancelRunRequest* request,
                                      v1::Run* response) override;
  grpc::ServerUnaryReactor* CancelBatch(grpc::CallbackServerContext* context,
                                        const v1::CancelBatchRequest* request,
                                        v1::Batch* response) override;
  grpc::ServerUnaryReactor* ListChannels(grpc::CallbackServerContext* context,
                                         const v1::ListChannelsRequest* request,
                                         v1::ListChannelsResponse* response) override;
  // request: a serialised StreamSeriesRequest; writes serialised SeriesChunks.
  grpc::ServerWriteReactor<grpc::ByteBuffer>* StreamSeries(
      grpc::CallbackServerContext* context, const grpc::ByteBuffer* request) override;
  grpc::ServerUnaryReactor* GetDecomposition(grpc::CallbackServerContext* context,
                                             const v1::GetDecompositionRequest* request,
                                             v1::Decomposition* response) override;
  // request: a serialised StreamDecompositionRequest; writes serialised SeriesChunks.
  grpc::ServerWriteReactor<grpc::ByteBuffer>* StreamDecomposition(
      grpc::CallbackServerContext* context, const grpc::ByteBuffer* request) override;
  grpc::ServerUnaryReactor* GetSpectra(grpc::CallbackServerContext* context,
                                       const v1::GetSpectraRequest* request,
                                       v1::SpectraResponse* response) override;
  grpc::ServerUnaryReactor* CompareRuns(grpc::CallbackServerContext* context,
                                        const v1::CompareRunsRequest* request,
                                        v1::CompareRunsResponse* response) override;
  grpc::ServerUnaryReactor* CompareDecompositions(
      grpc::CallbackServerContext* context, const v1::CompareDecompositionsRequest* request,
      v1::CompareDecompositionsResponse* response) override;
  grpc::ServerUnaryReactor* Delete(grpc::CallbackServerContext* context,
                                   const v1::DeleteRequest* request,
                                   v1::DeletionReport* response) override;
  grpc::ServerUnaryReactor* Prune(grpc::CallbackServerContext* context,
                                  const v1::PruneRequest* request,
                                  v1::DeletionReport* response) override;
  grpc::ServerReadReactor<v1::UploadChunk>* UploadMeasuredRun(
      grpc::CallbackServerContext* context, v1::UploadResponse* response) override;

 private:
  template <typename Work>
  grpc::ServerUnaryReactor* unary(grpc::CallbackServerContext* context, Work work);
  template <typename Request, typename ListNames, typename ReadWhole, typename ReadWindow>
  grpc::ServerWriteReactor<grpc::ByteBuffer>* stream_chunks(grpc::CallbackServerContext* context,
                                                            const grpc::ByteBuffer* request,
                                                            ListNames list_names,
                                                            ReadWhole read_whole,
                                                            ReadWindow read_window);
  // UNAUTHENTICATED when a token is configured and the call does not carry it.
  std::optional<grpc::Status> refuse(grpc::CallbackServerContext* context) const;

  ServiceCore& core_;
  RunsServiceOptions options_;
  // Buffers of the series streams' samples, reused from fetch to fetch (runs_service.cpp).
  std::shared_ptr<SampleBufferPool> buffers_;
  boost::asio::thread_pool pool_;
};

}  // namespace basintwin::server
