// The basintwin.v1.CaseCatalog service: the case catalogue over gRPC. The catalogue itself
// comes from a CatalogSource (the engine's, in the shipped binary), so this transport layer
// does not depend on the engine.
#pragma once

#include <optional>
#include <string>

#include "basintwin/v1/catalog.grpc.pb.h"
#include "server/core/errors.hpp"

namespace basintwin::server {

class CatalogSource {
 public:
  virtual ~CatalogSource() = default;
  // Every catalogue case, in catalogue order.
  virtual void list(v1::ListCasesResponse* response) const = 0;
  // One case; false when the name is unknown.
  virtual bool get(const std::string& name, v1::GetCaseResponse* response) const = 0;
  // Known names, for the NOT_FOUND message.
  virtual std::string names() const = 0;
  // Validates a user case with the engine's case rules. Throws ServiceError
  // (kInvalidArgument) whose message names every bad field and whose field() is the first.
  virtual void validate(const std::string& spec_json, v1::ValidateCaseResponse* response) const = 0;
};

// GetCase's NOT_FOUND for an unknown name, shared by both transports.
ServiceError unknown_case(const CatalogSource& source, const std::string& name);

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
