// Page tokens and sample spans, the pure parts of the listing and results rooms. Source: the
// token format of docs/server.md ("Paging": a letter for the list and its order, then the
// last id of the page) and the sample grid t_i = start + i dt with a tolerance of 1e-9 of a
// step at the window's ends.
#include <gtest/gtest.h>

#include "server/core/errors.hpp"
#include "server/core/listing.hpp"
#include "server/core/results.hpp"

namespace bs = basintwin::server;

TEST(PageTokens, RoundTripForEachListAndOrder) {
  for (const char list : {'r', 'b'}) {
    for (const auto order : {bs::ListOrder::kOldestFirst, bs::ListOrder::kNewestFirst}) {
      const std::string token = bs::encode_page_token(list, order, 12345);
      EXPECT_EQ(bs::decode_page_token(token, list, order), 12345) << token;
    }
  }
  EXPECT_EQ(bs::encode_page_token('r', bs::ListOrder::kNewestFirst, 7), "R7");
  EXPECT_EQ(bs::decode_page_token("", 'r', bs::ListOrder::kOldestFirst), 0);
}

TEST(PageTokens, ATokenOfAnotherListOrOrderOrMalformedIsRefusedNamingPageToken) {
  const auto refused = [](const std::string& token, char list, bs::ListOrder order,
                          const std::string& says) {
    try {
      bs::decode_page_token(token, list, order);
      ADD_FAILURE() << token << " was accepted";
    } catch (const bs::ServiceError& e) {
      EXPECT_EQ(e.code(), bs::ErrorCode::kInvalidArgument);
      EXPECT_EQ(e.field(), "page_token");
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  refused("b12", 'r', bs::ListOrder::kOldestFirst, "next_page_token returned by the same list");
  refused("R12", 'r', bs::ListOrder::kOldestFirst, "returned for order newest_first");
  refused("r12", 'r', bs::ListOrder::kNewestFirst, "returned for order oldest_first");
  refused("r", 'r', bs::ListOrder::kOldestFirst, "must be empty or");
  refused("r1x", 'r', bs::ListOrder::kOldestFirst, "must be empty or");
  refused("r123456789012345678901", 'r', bs::ListOrder::kOldestFirst, "must be empty or");
}

TEST(SampleSpans, WindowsTakeTheSamplesWithinToANanoStep) {
  // 0, 0.1, ..., 1.0 s: 11 samples.
  EXPECT_EQ(bs::samples_within(0.0, 0.1, 11, {}, {}).first, 0);
  EXPECT_EQ(bs::samples_within(0.0, 0.1, 11, {}, {}).last, 10);
  // 0.3 s is a sample although 0.3 / 0.1 = 2.9999999999999996.
  EXPECT_EQ(bs::samples_within(0.0, 0.1, 11, 0.3, 0.7).first, 3);
  EXPECT_EQ(bs::samples_within(0.0, 0.1, 11, 0.3, 0.7).last, 7);
  EXPECT_EQ(bs::samples_within(0.0, 0.1, 11, 0.31, 0.69).first, 4);
  EXPECT_EQ(bs::samples_within(0.0, 0.1, 11, 0.31, 0.69).last, 6);
  // Windows reaching past the record are cut to it; one that holds no sample is empty.
  EXPECT_EQ(bs::samples_within(0.0, 0.1, 11, -5.0, 50.0).first, 0);
  EXPECT_EQ(bs::samples_within(0.0, 0.1, 11, -5.0, 50.0).last, 10);
  const auto none = bs::samples_within(0.0, 0.1, 11, 0.31, 0.39);
  EXPECT_LT(none.last, none.first);
}
