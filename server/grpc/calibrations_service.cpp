#include "server/grpc/calibrations_service.hpp"

#include <boost/asio/post.hpp>
#include <mutex>

#include "server/grpc/auth.hpp"
#include "server/grpc/reactors.hpp"
#include "server/api/convert.hpp"
#include "server/grpc/status.hpp"

namespace basintwin::server {

namespace {

// Streams a calibration's records from a subscription until a final state.
class WatchCalibrationReactor final : public grpc::ServerWriteReactor<v1::Calibration> {
 public:
  WatchCalibrationReactor(Calibrations& calibrations, std::int64_t id,
                          const std::optional<grpc::Status>& refused) {
    Subscription subscription;
    grpc::Status status = refused.value_or(grpc::Status::OK);
    if (!refused) {
      status = status_of([&] {
        subscription = calibrations.watch(id, [this](const CalibrationRecord& r) { on_record(r); });
      });
    }
    std::lock_guard lock(mutex_);
    subscription_ = std::move(subscription);
    if (!status.ok()) finish_locked(status);
  }
  void OnWriteDone(bool ok) override {
    std::lock_guard lock(mutex_);
    writing_ = false;
    if (!ok) {
      finish_locked(grpc::Status(grpc::StatusCode::CANCELLED, "the client stopped reading"));
      return;
    }
    if (current_.state() >= v1::RUN_STATE_SUCCEEDED) {
      finish_locked(grpc::Status::OK);
      return;
    }
    write_pending_locked();
  }
  void OnCancel() override {
    std::lock_guard lock(mutex_);
    if (!writing_) finish_locked(grpc::Status::CANCELLED);
  }
  void OnDone() override {
    subscription_.reset();
    delete this;
  }

 private:
  void on_record(const CalibrationRecord& record) {
    std::lock_guard lock(mutex_);
    if (finished_) return;
    v1::Calibration proto;
    to_proto(record, &proto);
    pending_ = std::move(proto);
    if (!writing_) write_pending_locked();
  }
  void write_pending_locked() {
    if (finished_ || !pending_) return;
    current_ = std::move(*pending_);
    pending_.reset();
    writing_ = true;
    StartWrite(&current_);
  }
  void finish_locked(const grpc::Status& status) {
    if (finished_) return;
    finished_ = true;
    Finish(status);
  }
  std::recursive_mutex mutex_;
  Subscription subscription_;
  std::optional<v1::Calibration> pending_;
  v1::Calibration current_;
  bool writing_ = false;
  bool finished_ = false;
};

}  // namespace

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
  return new WatchCalibrationReactor(calibrations_, request->id(),
                                     check_bearer(context, auth_token_));
}

grpc::ServerUnaryReactor* CalibrationsService::Cancel(grpc::CallbackServerContext* context,
                                                      const v1::CancelCalibrationRequest* request,
                                                      v1::Calibration* response) {
  return unary(context, [this, request, response] {
    to_proto(calibrations_.cancel(request->id()), response);
  });
}

}  // namespace basintwin::server
