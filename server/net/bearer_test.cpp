// The bearer rule of both transports: the scheme in any case (RFC 7235 section 2.1), one or
// more spaces, then exactly the token; anything else is refused.
#include "server/net/bearer.hpp"

#include <gtest/gtest.h>

namespace basintwin::server {
namespace {

constexpr std::string_view kToken = "0123456789abcdef-secret";

TEST(BearerMatches, TheSchemeIsCaseInsensitive) {
  for (const char* scheme : {"Bearer", "bearer", "BEARER", "bEaReR"}) {
    EXPECT_TRUE(bearer_matches(std::string(scheme) + " " + std::string(kToken), kToken)) << scheme;
  }
  EXPECT_TRUE(bearer_matches("Bearer   " + std::string(kToken), kToken)) << "1*SP";
}

TEST(BearerMatches, AnythingButTheExactTokenIsRefused) {
  const std::string token(kToken);
  for (const std::string& value :
       {std::string(), std::string("Bearer"), std::string("Bearer "), token, "Bearer" + token,
        "Basic " + token, "Bearers " + token, "Bearer " + token + "x", "Bearer " + token + " ",
        "Bearer " + token.substr(0, token.size() - 1), "Bearer\t" + token, " Bearer " + token,
        "Bearer " + std::string("0123456789ABCDEF-secret")}) {
    EXPECT_FALSE(bearer_matches(value, kToken)) << "'" << value << "'";
  }
}

}  // namespace
}  // namespace basintwin::server
