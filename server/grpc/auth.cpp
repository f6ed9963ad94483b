#include "server/grpc/auth.hpp"

#include <string_view>

namespace basintwin::server {

std::optional<grpc::Status> check_bearer(const grpc::CallbackServerContext* context,
                                         const std::optional<std::string>& token) {
  constexpr std::string_view kBearer = "Bearer ";
  if (!token) return std::nullopt;
  const auto& metadata = context->client_metadata();
  const auto it = metadata.find("authorization");
  if (it != metadata.end()) {
    const std::string_view value(it->second.data(), it->second.size());
    if (value.starts_with(kBearer) && value.substr(kBearer.size()) == *token) return std::nullopt;
  }
  return grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                      "authorization = missing or wrong: this server needs metadata "
                      "'authorization: Bearer <token>'");
}

}  // namespace basintwin::server
