// The HTTP series routes' hand-written JSON against protobuf's own JSON mapping of the same
// basintwin.v1.SeriesChunk (the reference: what the routes answered before, and what a
// client's protobuf JSON parser reads): the same fields with the same values, and every
// double reading back to the same bits, for awkward values (the extremes, subnormals, -0,
// NaN and the infinities, values whose shortest text is 17 digits).
#include "server/http/series_json.hpp"

#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <system_error>
#include <vector>

#include "basintwin/v1/runs.pb.h"

namespace basintwin::server {
namespace {

std::string protobuf_json(const Channel& channel) {
  v1::SeriesChunk chunk;
  chunk.set_channel(channel.name);
  chunk.set_start_time_s(channel.start_time);
  chunk.set_dt_s(channel.dt);
  chunk.set_first_index(0);
  chunk.set_total_samples(static_cast<std::int64_t>(channel.values.size()));
  chunk.mutable_values()->Add(channel.values.begin(), channel.values.end());
  chunk.set_last(true);
  google::protobuf::util::JsonPrintOptions options;
  options.always_print_primitive_fields = true;
  std::string out;
  EXPECT_TRUE(google::protobuf::util::MessageToJsonString(chunk, &out, options).ok());
  return out;
}

// The samples of a chunk's JSON text as the doubles they stand for, read token by token with
// std::from_chars (a JSON library reads "-0" as the integer 0 and loses the sign; a browser's
// JSON.parse keeps it): "NaN" and the infinities as protobuf writes them.
std::vector<double> samples_of(const std::string& text) {
  const auto begin = text.find("\"values\":[");
  const auto end = text.find(']', begin);
  EXPECT_NE(begin, std::string::npos);
  std::vector<double> out;
  std::size_t at = begin + 10;
  while (at < end) {
    auto next = text.find(',', at);
    if (next == std::string::npos || next > end) next = end;
    const std::string token = text.substr(at, next - at);
    if (token == "\"NaN\"") {
      out.push_back(std::numeric_limits<double>::quiet_NaN());
    } else if (token == "\"Infinity\"") {
      out.push_back(std::numeric_limits<double>::infinity());
    } else if (token == "\"-Infinity\"") {
      out.push_back(-std::numeric_limits<double>::infinity());
    } else {
      double v = 0.0;
      const auto [ptr, error] = std::from_chars(token.data(), token.data() + token.size(), v);
      EXPECT_TRUE(error == std::errc() && ptr == token.data() + token.size()) << token;
      out.push_back(v);
    }
    at = next + 1;
  }
  return out;
}

TEST(SeriesJson, EqualsProtobufsMappingFieldByFieldAndSampleBySample) {
  Channel channel{"eta.WG\"9\\", -5.25, 0.005, {}};
  const double inf = std::numeric_limits<double>::infinity();
  channel.values = {0.0,
                    -0.0,
                    0.1,
                    1.0 / 3.0,
                    -2.0,
                    1e-5,
                    123456789012345680.0,
                    std::numeric_limits<double>::max(),
                    std::numeric_limits<double>::lowest(),
                    std::numeric_limits<double>::min(),
                    std::numeric_limits<double>::denorm_min(),
                    std::nextafter(1.0, 2.0),
                    std::numeric_limits<double>::quiet_NaN(),
                    inf,
                    -inf};
  std::mt19937_64 random(20261222);
  for (int i = 0; i < 2000; ++i) {
    double v = std::bit_cast<double>(random());
    if (std::isfinite(v)) channel.values.push_back(v);
    channel.values.push_back(std::ldexp(static_cast<double>(random() >> 11), -53) - 0.5);
  }
  std::string mine;
  append_series_chunk_json(mine, channel);
  const auto ours = nlohmann::json::parse(mine);
  const auto reference = nlohmann::json::parse(protobuf_json(channel));
  ASSERT_EQ(ours.size(), reference.size()) << mine.substr(0, 200);
  for (const auto& [key, value] : reference.items()) {
    ASSERT_TRUE(ours.contains(key)) << key;
    if (key != "values") {
      EXPECT_EQ(ours.at(key), value) << key;
    }
  }
  EXPECT_EQ(ours.at("values").size(), reference.at("values").size());
  const auto a = samples_of(mine);
  const auto b = samples_of(protobuf_json(channel));
  ASSERT_EQ(a.size(), channel.values.size());
  ASSERT_EQ(b.size(), channel.values.size());
  for (std::size_t i = 0; i < channel.values.size(); ++i) {
    const double stored = channel.values[i];
    if (std::isnan(stored)) {
      EXPECT_TRUE(std::isnan(a[i]) && std::isnan(b[i])) << i;
      continue;
    }
    // The same bits as stored (so -0 stays -0), as protobuf's text reads back too.
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a[i]), std::bit_cast<std::uint64_t>(stored))
        << i << ": " << a[i] << " for " << stored;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(b[i]), std::bit_cast<std::uint64_t>(stored)) << i;
  }
  // The key order is protobuf's (field numbers) too: a reader comparing text sees the same
  // layout apart from the digits.
  EXPECT_EQ(mine.rfind("{\"channel\":", 0), 0u);
  EXPECT_NE(mine.find("],\"last\":true,\"totalSamples\":\""), std::string::npos);
}

TEST(SeriesJson, AnEmptyChannelIsAnEmptyList) {
  std::string out;
  append_series_chunk_json(out, Channel{"surge", 0.0, 0.01, {}});
  EXPECT_EQ(nlohmann::json::parse(out),
            nlohmann::json::parse(protobuf_json({"surge", 0.0, 0.01, {}})));
}

}  // namespace
}  // namespace basintwin::server
