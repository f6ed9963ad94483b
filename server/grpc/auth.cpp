#include "server/grpc/auth.hpp"

#include "server/net/bearer.hpp"

namespace basintwin::server {

std::optional<grpc::Status> check_bearer(const grpc::CallbackServerContext* context,
                                         const std::optional<std::string>& token) {
  if (!token) return std::nullopt;
  const auto& metadata = context->client_metadata();
  const auto it = metadata.find("authorization");
  if (it != metadata.end() &&
      bearer_matches(std::string_view(it->second.data(), it->second.size()), *token)) {
    return std::nullopt;
  }
  return grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                      "authorization = missing or wrong: this server needs metadata "
                      "'authorization: Bearer <token>' (the scheme in any case)");
}

}  // namespace basintwin::server
