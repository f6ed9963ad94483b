// Every method of a gRPC service, called generically from its descriptor: for tests that must
// cover each RPC (authentication, say) without a list that someone has to keep up to date. A
// method added to the .proto file is called by the next test run.
#pragma once

#include <google/protobuf/descriptor.h>
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <string>
#include <utility>
#include <vector>

namespace basintwin::testing {

struct MethodCallResult {
  std::string method;  // "/package.Service/Method", as on the wire
  bool client_streaming = false;
  bool server_streaming = false;
  grpc::Status status;
  int responses = 0;  // messages read before the status
};

// Calls `method` over `channel` through grpc::GenericStub: adds `metadata`, sends one request,
// the default instance of the method's input type serialised from its descriptor (so also
// to client-streaming methods), half-closes, reads every response and returns the status.
// Each call is bounded by `deadline`.
MethodCallResult call_generically(const std::shared_ptr<grpc::Channel>& channel,
                                  const google::protobuf::MethodDescriptor& method,
                                  const std::vector<std::pair<std::string, std::string>>& metadata,
                                  std::chrono::milliseconds deadline);

// call_generically for every method of `service`, in declaration order.
std::vector<MethodCallResult> call_every_method(
    const std::shared_ptr<grpc::Channel>& channel,
    const google::protobuf::ServiceDescriptor& service,
    const std::vector<std::pair<std::string, std::string>>& metadata,
    std::chrono::milliseconds deadline);

}  // namespace basintwin::testing
