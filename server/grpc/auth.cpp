#include "server/grpc/auth.hpp"

#include <fstream>
#include <stdexcept>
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

std::string read_bearer_token_file(const std::filesystem::path& file, std::string_view flag) {
  std::ifstream in(file);
  if (!in) throw std::invalid_argument(std::string(flag) + " = " + file.string() + ": cannot read it");
  std::string token;
  std::getline(in, token);
  const auto first = token.find_first_not_of(" \t\r\n");
  const auto last = token.find_last_not_of(" \t\r\n");
  token = first == std::string::npos ? "" : token.substr(first, last - first + 1);
  if (token.size() < 16) {
    throw std::invalid_argument(std::string(flag) + " = " + file.string() +
                                ": the token must be at least 16 characters");
  }
  return token;
}

}  // namespace basintwin::server
