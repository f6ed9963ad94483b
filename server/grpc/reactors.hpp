// The call shapes every service of the gRPC transport shares: a unary call checked for the
// bearer token and answered on the service's pool (never on gRPC's callback threads, which
// must not block on the store), and a stream refused at once.
#pragma once

#include <grpcpp/grpcpp.h>

#include <boost/asio/post.hpp>
#include <boost/asio/thread_pool.hpp>
#include <optional>
#include <string>
#include <utility>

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

}  // namespace basintwin::server
