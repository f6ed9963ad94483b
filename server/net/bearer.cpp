#include "server/net/bearer.hpp"

#include <fstream>
#include <stdexcept>

namespace basintwin::server {

bool bearer_matches(std::string_view authorization, std::string_view token) {
  constexpr std::string_view kScheme = "bearer";
  if (authorization.size() <= kScheme.size()) return false;
  for (std::size_t i = 0; i < kScheme.size(); ++i) {
    const char c = authorization[i];
    if ((c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c) != kScheme[i]) return false;
  }
  std::size_t at = kScheme.size();
  if (authorization[at] != ' ') return false;
  while (at < authorization.size() && authorization[at] == ' ') ++at;
  const std::string_view presented = authorization.substr(at);
  if (presented.size() != token.size()) return false;
  unsigned char difference = 0;
  for (std::size_t i = 0; i < token.size(); ++i) {
    difference |= static_cast<unsigned char>(presented[i] ^ token[i]);
  }
  return difference == 0;
}

std::string read_bearer_token_file(const std::filesystem::path& file, std::string_view flag) {
  std::ifstream in(file);
  if (!in)
    throw std::invalid_argument(std::string(flag) + " = " + file.string() + ": cannot read it");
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
