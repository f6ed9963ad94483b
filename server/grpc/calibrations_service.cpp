#include "server/grpc/calibrations_service.hpp"

#include "server/api/convert.hpp"
#include "server/grpc/auth.hpp"
#include "server/grpc/reactors.hpp"
#include "server/grpc/status.hpp"

namespace basintwin::server {

CalibrationsService::CalibrationsService(Calibrations& calibrations,
                                         std::optional<std::string> auth_token, int request_threads)
    : calibrations_(calibrations),
      auth_token_(std::move(auth_token)),
      pool_(static_cast<std::size_t>(std::max(1, request_threads))) {}

CalibrationsService::~CalibrationsService() { stop(); }

void CalibrationsService::stop() { pool_.join(); }

template <typename Work>
grpc::ServerUnaryReactor* CalibrationsService::unary(grpc::CallbackServerContext* context,
                                                     Work work) {
  return unary_on_pool(context, pool_, auth_token_, std::move(work));
}

grpc::ServerUnaryReactor* CalibrationsService::Submit(grpc::CallbackServerContext* context,
                                                      const v1::SubmitCalibrationRequest* request,
                                                      v1::Calibration* response) {
  return unary(context, [this, request, response] {
    to_proto(calibrations_.submit(request->spec_json(), request->label()), response);
  });
}

grpc::ServerUnaryReactor* CalibrationsService::Get(grpc::CallbackServerContext* context,
                                                   const v1::GetCalibrationRequest* request,
                                                   v1::Calibration* response) {
  return unary(context, [this, request, response] {
    to_proto(calibrations_.get(request->id(), request->details()), response);
  });
}

grpc::ServerUnaryReactor* CalibrationsService::List(grpc::CallbackServerContext* context,
                                                    const v1::ListCalibrationsRequest* request,
                                                    v1::ListCalibrationsResponse* response) {
  return unary(context, [this, request, response] {
    const auto page = calibrations_.list(from_proto(request->state()), request->page_size(),
                                         request->page_token());
    for (const auto& c : page.calibrations) to_proto(c, response->add_calibrations());
    response->set_next_page_token(page.next_page_token);
  });
}

grpc::ServerWriteReactor<v1::Calibration>* CalibrationsService::Watch(
    grpc::CallbackServerContext* context, const v1::WatchCalibrationRequest* request) {
  const std::int64_t id = request->id();
  return new WatchReactor<CalibrationRecord, v1::Calibration>(
      check_bearer(context, auth_token_), [&](Calibrations::Callback callback) {
        return calibrations_.watch(id, std::move(callback));
      });
}

grpc::ServerUnaryReactor* CalibrationsService::Cancel(grpc::CallbackServerContext* context,
                                                      const v1::CancelCalibrationRequest* request,
                                                      v1::Calibration* response) {
  return unary(context, [this, request, response] {
    to_proto(calibrations_.cancel(request->id()), response);
  });
}

}  // namespace basintwin::server
