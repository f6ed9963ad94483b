// series_chunk_frame against the protobuf library itself (the encoding it implements is
// protobuf's wire format: tags, varints, fixed 64-bit and length-delimited fields, proto3
// leaving out fields equal to zero): head + samples + tail must be byte for byte
// SeriesChunk::SerializeAsString() of the same fields, and parse back to them with every
// sample's bits intact, over names of 0, 1 and 200 bytes (a 2-byte length), zero, negative
// zero, NaN and ordinary times, first indices of 0, 1, 300, 2^40 and -5 (10 bytes), 0 to
// 70,000 samples of random bit patterns (lengths of 1 to 3 bytes), last set and not.
#include "server/api/series_wire.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "basintwin/v1/runs.pb.h"
#include "server/storage/channel.hpp"

namespace basintwin::server {
namespace {

// Random finite and non-finite bit patterns, signalling NaNs and subnormals included.
std::vector<double> random_samples(std::size_t count, std::mt19937_64& random) {
  std::vector<double> values(count);
  for (auto& value : values) value = std::bit_cast<double>(random());
  return values;
}

TEST(SeriesWire, FramedBytesAreTheSerialisedMessage) {
  std::mt19937_64 random(20);
  const std::string long_name(200, 'x');
  const double nan = std::numeric_limits<double>::quiet_NaN();
  int cases = 0;
  for (const std::string& name : {std::string(), std::string("eta.WG1"), long_name}) {
    for (const double start : {0.0, -0.0, 12.345, nan}) {
      for (const double dt : {0.0, 0.005}) {
        for (const std::int64_t first : {std::int64_t{0}, std::int64_t{1}, std::int64_t{300},
                                         std::int64_t{1} << 40, std::int64_t{-5}}) {
          for (const std::size_t count : {0u, 1u, 15u, 16u, 2047u, 12001u, 70000u}) {
            for (const bool last : {false, true}) {
              const std::int64_t total = last ? first + static_cast<std::int64_t>(count) : 0;
              const std::vector<double> values = random_samples(count, random);
              v1::SeriesChunk chunk;
              chunk.set_channel(name);
              chunk.set_start_time_s(start);
              chunk.set_dt_s(dt);
              chunk.set_first_index(first);
              chunk.mutable_values()->Add(values.begin(), values.end());
              chunk.set_last(last);
              chunk.set_total_samples(total);
              const std::string expected = chunk.SerializeAsString();

              const SeriesChunkFrame frame =
                  series_chunk_frame({name, start, dt, first, count, last, total});
              const std::vector<std::uint8_t> samples = encode_float64_le(values);
              std::string framed = frame.head;
              framed.append(reinterpret_cast<const char*>(samples.data()), samples.size());
              framed += frame.tail;
              ASSERT_EQ(framed, expected)
                  << "name of " << name.size() << " bytes, start " << start << ", first " << first
                  << ", " << count << " samples, last " << last;

              v1::SeriesChunk parsed;
              ASSERT_TRUE(parsed.ParseFromString(framed));
              EXPECT_EQ(parsed.channel(), name);
              EXPECT_EQ(std::bit_cast<std::uint64_t>(parsed.start_time_s()),
                        std::bit_cast<std::uint64_t>(start));
              EXPECT_EQ(parsed.first_index(), first);
              EXPECT_EQ(parsed.last(), last);
              EXPECT_EQ(parsed.total_samples(), total);
              ASSERT_EQ(static_cast<std::size_t>(parsed.values_size()), count);
              for (std::size_t i = 0; i < count; ++i) {
                ASSERT_EQ(std::bit_cast<std::uint64_t>(parsed.values(static_cast<int>(i))),
                          std::bit_cast<std::uint64_t>(values[i]))
                    << i;
              }
              ++cases;
            }
          }
        }
      }
    }
  }
  EXPECT_EQ(cases, 3 * 4 * 2 * 5 * 7 * 2);
}

}  // namespace
}  // namespace basintwin::server
