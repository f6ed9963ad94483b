#include "tests/testing/grpc_methods.hpp"

#include <google/protobuf/dynamic_message.h>
#include <grpcpp/generic/generic_stub.h>

#include <memory>

namespace basintwin::testing {
namespace {

void* tag(std::intptr_t n) { return reinterpret_cast<void*>(n); }

// Waits for the one operation started on `queue`; its ok flag.
bool next(grpc::CompletionQueue& queue) {
  void* got = nullptr;
  bool ok = false;
  if (!queue.Next(&got, &ok)) return false;
  return ok;
}

}  // namespace

MethodCallResult call_generically(const std::shared_ptr<grpc::Channel>& channel,
                                  const google::protobuf::MethodDescriptor& method,
                                  const std::vector<std::pair<std::string, std::string>>& metadata,
                                  std::chrono::milliseconds deadline) {
  MethodCallResult result;
  result.method = "/" + method.service()->full_name() + "/" + method.name();
  result.client_streaming = method.client_streaming();
  result.server_streaming = method.server_streaming();

  google::protobuf::DynamicMessageFactory factory;
  const std::unique_ptr<google::protobuf::Message> request(
      factory.GetPrototype(method.input_type())->New());
  const std::string bytes = request->SerializeAsString();
  grpc::Slice slice(bytes);
  const grpc::ByteBuffer request_buffer(&slice, 1);

  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + deadline);
  for (const auto& [key, value] : metadata) context.AddMetadata(key, value);
  grpc::GenericStub stub(channel);
  grpc::CompletionQueue queue;
  // One operation at a time, each waited for: the call is sequential, like a blocking stub.
  auto call = stub.PrepareCall(&context, result.method, &queue);
  call->StartCall(tag(1));
  bool ok = next(queue);
  if (ok) {
    call->Write(request_buffer, tag(2));
    ok = next(queue);
  }
  if (ok) {
    call->WritesDone(tag(3));
    ok = next(queue);
  }
  for (;;) {
    grpc::ByteBuffer response;
    call->Read(&response, tag(4));
    if (!next(queue)) break;
    ++result.responses;
  }
  call->Finish(&result.status, tag(5));
  next(queue);
  queue.Shutdown();
  void* got = nullptr;
  bool drained_ok = false;
  while (queue.Next(&got, &drained_ok)) {
  }
  return result;
}

std::vector<MethodCallResult> call_every_method(
    const std::shared_ptr<grpc::Channel>& channel,
    const google::protobuf::ServiceDescriptor& service,
    const std::vector<std::pair<std::string, std::string>>& metadata,
    std::chrono::milliseconds deadline) {
  std::vector<MethodCallResult> results;
  for (int i = 0; i < service.method_count(); ++i) {
    results.push_back(call_generically(channel, *service.method(i), metadata, deadline));
  }
  return results;
}

}  // namespace basintwin::testing
