// The generated contract round-trips through the wire format and the JSON mapping that the
// HTTP gateway uses, and the service descriptor has the documented methods.
#include <google/protobuf/descriptor.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "basintwin/v1/catalog.grpc.pb.h"
#include "basintwin/v1/catalog.pb.h"

TEST(ProtoContract, CaseSummaryRoundTripsBinaryAndJson) {
  basintwin::v1::CaseSummary summary;
  summary.set_name("F14");
  summary.set_tp_s(2.245);
  summary.set_phase_deg(180.0);

  basintwin::v1::CaseSummary parsed;
  ASSERT_TRUE(parsed.ParseFromString(summary.SerializeAsString()));
  EXPECT_EQ(parsed.name(), "F14");
  EXPECT_DOUBLE_EQ(parsed.tp_s(), 2.245);

  std::string json;
  ASSERT_TRUE(google::protobuf::util::MessageToJsonString(summary, &json).ok());
  EXPECT_NE(json.find("\"tpS\":2.245"), std::string::npos) << json;
  basintwin::v1::CaseSummary from_json;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json, &from_json).ok());
  EXPECT_DOUBLE_EQ(from_json.phase_deg(), 180.0);
}

TEST(ProtoContract, CatalogServiceHasDocumentedMethods) {
  const auto* service = google::protobuf::DescriptorPool::generated_pool()->FindServiceByName(
      "basintwin.v1.CaseCatalog");
  ASSERT_NE(service, nullptr);
  EXPECT_NE(service->FindMethodByName("ListCases"), nullptr);
  EXPECT_NE(service->FindMethodByName("GetCase"), nullptr);
}
