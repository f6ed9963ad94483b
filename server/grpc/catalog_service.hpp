// The basintwin.v1.CaseCatalog service: the case catalogue over gRPC. The catalogue itself
// comes from the core's CatalogSource port (the engine's, in the shipped binary), so this
// transport layer does not depend on the engine.
#pragma once

#include <optional>
#include <string>

#include "basintwin/v1/catalog.grpc.pb.h"
#include "server/core/catalog_source.hpp"

namespace basintwin::server {

class CatalogService final : public v1::CaseCatalog::CallbackService {
 public:
  CatalogService(const CatalogSource& source, std::optional<std::string> auth_token);

  grpc::ServerUnaryReactor* ListCases(grpc::CallbackServerContext* context,
                                      const v1::ListCasesRequest* request,
                                      v1::ListCasesResponse* response) override;
  grpc::ServerUnaryReactor* GetCase(grpc::CallbackServerContext* context,
                                    const v1::GetCaseRequest* request,
                                    v1::GetCaseResponse* response) override;
  grpc::ServerUnaryReactor* ValidateCase(grpc::CallbackServerContext* context,
                                         const v1::ValidateCaseRequest* request,
                                         v1::ValidateCaseResponse* response) override;

 private:
  const CatalogSource& source_;
  std::optional<std::string> auth_token_;
};

}  // namespace basintwin::server
