// The call shapes every service of the gRPC transport shares: a unary call checked for the
// bearer token and answered on the service's pool (never on gRPC's callback threads, which
// must not block on the store), a stream refused at once, a watch that streams a record's
// snapshots until a final state, and a client stream read message by message and stored on
// the pool.
#pragma once

#include <grpcpp/grpcpp.h>

#include <boost/asio/post.hpp>
#include <boost/asio/thread_pool.hpp>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <utility>

#include "basintwin/v1/runs.pb.h"
#include "server/api/convert.hpp"
#include "server/core/watch.hpp"
#include "server/grpc/auth.hpp"
#include "server/grpc/status.hpp"

namespace basintwin::server {

// Refuses the call without a valid token (UNAUTHENTICATED); otherwise runs `work` on `pool`
// and finishes with status_of(work): a ServiceError by its code, anything else INTERNAL. A
// call its client cancelled while it waited for the pool finishes CANCELLED without working.
template <typename Work>
grpc::ServerUnaryReactor* unary_on_pool(grpc::CallbackServerContext* context,
                                        boost::asio::thread_pool& pool,
                                        const std::optional<std::string>& token, Work work) {
  auto* reactor = context->DefaultReactor();
  if (auto refused = check_bearer(context, token)) {
    reactor->Finish(*refused);
    return reactor;
  }
  boost::asio::post(pool, [reactor, context, work = std::move(work)]() mutable {
    if (context->IsCancelled()) {
      reactor->Finish(grpc::Status::CANCELLED);
      return;
    }
    reactor->Finish(status_of(work));
  });
  return reactor;
}

// A client-streaming reactor that reads nothing and finishes with `status` (a refused
// upload); it deletes itself when gRPC is done with it.
template <typename Request>
grpc::ServerReadReactor<Request>* refusing_reader(const grpc::Status& status) {
  class Refusal final : public grpc::ServerReadReactor<Request> {
   public:
    explicit Refusal(const grpc::Status& refusal) { this->Finish(refusal); }
    void OnDone() override { delete this; }
  };
  return new Refusal(status);
}

// Streams a record's snapshots from a core subscription (a run, a batch, a calibration)
// until its state is final (SUCCEEDED, FAILED or CANCELLED), converting each with to_proto.
// A slow client gets the latest snapshot, not a backlog. `refused` (a missing token) finishes
// the stream at once without subscribing; so does an error subscribe throws (an unknown id),
// by status_of. It deletes itself when gRPC is done with it.
template <typename Record, typename Proto>
class WatchReactor final : public grpc::ServerWriteReactor<Proto> {
 public:
  using Callback = std::function<void(const Record&)>;
  using Subscribe = std::function<Subscription(Callback)>;

  WatchReactor(const std::optional<grpc::Status>& refused, const Subscribe& subscribe) {
    Subscription subscription;
    grpc::Status status = refused.value_or(grpc::Status::OK);
    if (!refused) {
      status = status_of(
          [&] { subscription = subscribe([this](const Record& record) { on_record(record); }); });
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
    if (is_final(current_.state())) {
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
    subscription_.reset();  // waits for a callback in flight
    delete this;
  }

 private:
  static bool is_final(v1::RunState state) {
    return state == v1::RUN_STATE_SUCCEEDED || state == v1::RUN_STATE_FAILED ||
           state == v1::RUN_STATE_CANCELLED;
  }
  void on_record(const Record& record) {
    std::lock_guard lock(mutex_);
    if (finished_) return;
    Proto proto;
    to_proto(record, &proto);
    pending_ = std::move(proto);
    if (!writing_) write_pending_locked();
  }
  void write_pending_locked() {
    if (finished_ || !pending_) return;
    current_ = std::move(*pending_);
    pending_.reset();
    writing_ = true;
    this->StartWrite(&current_);
  }
  void finish_locked(const grpc::Status& status) {
    if (finished_) return;
    finished_ = true;
    this->Finish(status);
  }

  std::recursive_mutex mutex_;
  Subscription subscription_;
  std::optional<Proto> pending_;
  Proto current_;
  bool writing_ = false;
  bool finished_ = false;
};

// A client stream (an upload) read message by message into `sink`, then stored on `pool`:
//   sink.absorb(const Request&)  checks and keeps one message; a throw ends the stream with
//                                its status (status_of), e.g. past the size limit;
//   sink.check_complete()        once the client has sent everything, on gRPC's thread;
//   sink.store()                 then on the pool (it writes to the store); the call finishes
//                                with its status.
// It deletes itself when gRPC is done with it.
template <typename Request, typename Sink>
class PooledReader final : public grpc::ServerReadReactor<Request> {
 public:
  PooledReader(boost::asio::thread_pool& pool, Sink sink) : pool_(pool), sink_(std::move(sink)) {
    this->StartRead(&request_);
  }

  void OnReadDone(bool ok) override {
    if (!ok) {
      complete();
      return;
    }
    const grpc::Status status = status_of([&] { sink_.absorb(request_); });
    if (!status.ok()) {
      this->Finish(status);
      return;
    }
    this->StartRead(&request_);
  }
  void OnDone() override { delete this; }

 private:
  void complete() {
    const grpc::Status checked = status_of([&] { sink_.check_complete(); });
    if (!checked.ok()) {
      this->Finish(checked);
      return;
    }
    boost::asio::post(pool_, [this] { this->Finish(status_of([&] { sink_.store(); })); });
  }

  boost::asio::thread_pool& pool_;
  Sink sink_;
  Request request_;
};

}  // namespace basintwin::server
