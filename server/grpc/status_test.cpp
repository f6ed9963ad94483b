// The one mapping from domain errors to gRPC status codes (docs/server.md), and that
// nothing thrown escapes status_of().
#include "server/grpc/status.hpp"

#include <gtest/gtest.h>

#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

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

// The field an error names travels typed, as gRPC's rich error model defines it: a
// google.rpc.Status in the binary details holding one google.rpc.BadRequest.
TEST(GrpcStatus, AFieldTravelsAsABadRequestFieldViolation) {
  const auto status = to_grpc_status(invalid_argument("spec_json.wave.hs", "-1", "must be > 0 m"));
  ASSERT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  google::rpc::Status details;
  ASSERT_TRUE(details.ParseFromString(status.error_details()));
  EXPECT_EQ(details.code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_EQ(details.message(), status.error_message());
  ASSERT_EQ(details.details_size(), 1);
  google::rpc::BadRequest bad_request;
  ASSERT_TRUE(details.details(0).UnpackTo(&bad_request));
  EXPECT_EQ(details.details(0).type_url(), "type.googleapis.com/google.rpc.BadRequest");
  ASSERT_EQ(bad_request.field_violations_size(), 1);
  EXPECT_EQ(bad_request.field_violations(0).field(), "spec_json.wave.hs");
  EXPECT_EQ(bad_request.field_violations(0).description(), status.error_message());

  const auto not_found_status = to_grpc_status(not_found("run", 4));
  EXPECT_EQ(not_found_status.error_code(), grpc::StatusCode::NOT_FOUND);
  const auto plain = to_grpc_status(ServiceError(ErrorCode::kInternal, "disk full"));
  EXPECT_TRUE(plain.error_details().empty()) << "no field, no details";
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
