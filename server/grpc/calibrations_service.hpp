// basintwin.v1.Calibrations over the core's calibration jobs (server/core/calibrations.hpp),
// with gRPC's callback API like RunsService: unary calls on a small request pool, Watch a
// reactor fed by a subscription (latest record wins for a slow client).
#pragma once

#include <boost/asio/thread_pool.hpp>
#include <optional>
#include <string>

#include "basintwin/v1/calibration.grpc.pb.h"
#include "server/core/calibrations.hpp"

namespace basintwin::server {

class CalibrationsService final : public v1::Calibrations::CallbackService {
 public:
  CalibrationsService(Calibrations& calibrations, std::optional<std::string> auth_token,
                      int request_threads = 2);
  ~CalibrationsService() override;
  // Finishes calls still waiting for the request pool; call after the gRPC server stopped.
  void stop();

  grpc::ServerUnaryReactor* Submit(grpc::CallbackServerContext* context,
                                   const v1::SubmitCalibrationRequest* request,
                                   v1::Calibration* response) override;
  grpc::ServerUnaryReactor* Get(grpc::CallbackServerContext* context,
                                const v1::GetCalibrationRequest* request,
                                v1::Calibration* response) override;
  grpc::ServerUnaryReactor* List(grpc::CallbackServerContext* context,
                                 const v1::ListCalibrationsRequest* request,
                                 v1::ListCalibrationsResponse* response) override;
  grpc::ServerWriteReactor<v1::Calibration>* Watch(
      grpc::CallbackServerContext* context, const v1::WatchCalibrationRequest* request) override;
  grpc::ServerUnaryReactor* Cancel(grpc::CallbackServerContext* context,
                                   const v1::CancelCalibrationRequest* request,
                                   v1::Calibration* response) override;

 private:
  template <typename Work>
  grpc::ServerUnaryReactor* unary(grpc::CallbackServerContext* context, Work work);

  Calibrations& calibrations_;
  std::optional<std::string> auth_token_;
  boost::asio::thread_pool pool_;
};

}  // namespace basintwin::server
