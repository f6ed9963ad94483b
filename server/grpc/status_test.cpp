// The one mapping from domain errors to gRPC status codes (docs/server.md), and that
// nothing thrown escapes status_of().
#include "server/grpc/status.hpp"

#include <gtest/gtest.h>

namespace basintwin::server {
namespace {

TEST(GrpcStatus, EveryDomainCodeMapsToItsGrpcCode) {
  const std::vector<std::pair<ErrorCode, grpc::StatusCode>> expected{
      {ErrorCode::kInvalidArgument, grpc::StatusCode::INVALID_ARGUMENT},
      {ErrorCode::kNotFound, grpc::StatusCode::NOT_FOUND},
      {ErrorCode::kFailedPrecondition, grpc::StatusCode::FAILED_PRECONDITION},
      {ErrorCode::kResourceExhausted, grpc::StatusCode::RESOURCE_EXHAUSTED},
      {ErrorCode::kUnauthenticated, grpc::StatusCode::UNAUTHENTICATED},
      {ErrorCode::kInternal, grpc::StatusCode::INTERNAL},
  };
  for (const auto& [domain, code] : expected) {
    const auto status = to_grpc_status(ServiceError(domain, "tp = -1: must be > 0 s"));
    EXPECT_EQ(status.error_code(), code) << to_string(domain);
    EXPECT_EQ(status.error_message(), "tp = -1: must be > 0 s");
  }
}

TEST(GrpcStatus, StatusOfCatchesEverything) {
  EXPECT_TRUE(status_of([] {}).ok());
  EXPECT_EQ(status_of([] { throw not_found("run", 4); }).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(status_of([] { throw std::runtime_error("disk full"); }).error_code(),
            grpc::StatusCode::INTERNAL);
  EXPECT_EQ(status_of([] { throw 7; }).error_code(), grpc::StatusCode::INTERNAL);
}

}  // namespace
}  // namespace basintwin::server
