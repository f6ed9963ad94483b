#include "server/grpc/catalog_service.hpp"

#include "server/grpc/auth.hpp"
#include "server/grpc/status.hpp"

namespace basintwin::server {

ServiceError unknown_case(const CatalogSource& source, const std::string& name) {
  return ServiceError(
      ErrorCode::kNotFound,
      "name = \"" + name + "\" is not a catalogue case; known cases: " + source.names(), "name");
}

CatalogService::CatalogService(const CatalogSource& source, std::optional<std::string> auth_token)
    : source_(source), auth_token_(std::move(auth_token)) {}

// The catalogue is small and in memory: answering inline does not block the callback
// threads for longer than a few microseconds.
grpc::ServerUnaryReactor* CatalogService::ListCases(grpc::CallbackServerContext* context,
                                                    const v1::ListCasesRequest*,
                                                    v1::ListCasesResponse* response) {
  auto* reactor = context->DefaultReactor();
  if (auto refused = check_bearer(context, auth_token_)) {
    reactor->Finish(*refused);
    return reactor;
  }
  reactor->Finish(status_of([&] { source_.list(response); }));
  return reactor;
}

grpc::ServerUnaryReactor* CatalogService::GetCase(grpc::CallbackServerContext* context,
                                                  const v1::GetCaseRequest* request,
                                                  v1::GetCaseResponse* response) {
  auto* reactor = context->DefaultReactor();
  if (auto refused = check_bearer(context, auth_token_)) {
    reactor->Finish(*refused);
    return reactor;
  }
  reactor->Finish(status_of([&] {
    if (!source_.get(request->name(), response)) throw unknown_case(source_, request->name());
  }));
  return reactor;
}

// Parsing a case is microseconds to a millisecond (no run): inline like the others.
grpc::ServerUnaryReactor* CatalogService::ValidateCase(grpc::CallbackServerContext* context,
                                                       const v1::ValidateCaseRequest* request,
                                                       v1::ValidateCaseResponse* response) {
  auto* reactor = context->DefaultReactor();
  if (auto refused = check_bearer(context, auth_token_)) {
    reactor->Finish(*refused);
    return reactor;
  }
  reactor->Finish(status_of([&] { source_.validate(request->spec_json(), response); }));
  return reactor;
}

}  // namespace basintwin::server
