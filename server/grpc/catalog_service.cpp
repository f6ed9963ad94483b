#include "server/grpc/catalog_service.hpp"

#include "server/api/convert.hpp"
#include "server/grpc/auth.hpp"
#include "server/grpc/status.hpp"

namespace basintwin::server {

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
  reactor->Finish(status_of([&] { to_proto(source_.list(), response); }));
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
    const auto entry = source_.get(request->name());
    if (!entry) throw unknown_case(source_, request->name());
    to_proto(*entry, response);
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
  reactor->Finish(status_of([&] { to_proto(source_.validate(request->spec_json()), response); }));
  return reactor;
}

}  // namespace basintwin::server
