#include "server/api/series_wire.hpp"

#include <bit>
#include <cstring>

namespace basintwin::server {

namespace {

// Wire types (protobuf encoding): varint, 64-bit, length-delimited.
constexpr std::uint32_t kVarint = 0;
constexpr std::uint32_t kFixed64 = 1;
constexpr std::uint32_t kLengthDelimited = 2;

void put_varint(std::string& out, std::uint64_t value) {
  while (value >= 0x80) {
    out.push_back(static_cast<char>((value & 0x7f) | 0x80));
    value >>= 7;
  }
  out.push_back(static_cast<char>(value));
}

void put_tag(std::string& out, std::uint32_t field, std::uint32_t wire_type) {
  put_varint(out, (field << 3) | wire_type);
}

void put_fixed64(std::string& out, std::uint64_t bits) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((bits >> (8 * i)) & 0xff));
}

void put_double(std::string& out, std::uint32_t field, double value) {
  const auto bits = std::bit_cast<std::uint64_t>(value);
  if (bits == 0) return;  // +0.0 is the default; -0.0 is sent
  put_tag(out, field, kFixed64);
  put_fixed64(out, bits);
}

void put_int64(std::string& out, std::uint32_t field, std::int64_t value) {
  if (value == 0) return;
  put_tag(out, field, kVarint);
  put_varint(out, static_cast<std::uint64_t>(value));  // a negative int64 takes 10 bytes
}

}  // namespace

SeriesChunkFrame series_chunk_frame(const SeriesChunkFields& fields) {
  SeriesChunkFrame frame;
  frame.head.reserve(fields.channel.size() + 48);
  if (!fields.channel.empty()) {
    put_tag(frame.head, 1, kLengthDelimited);
    put_varint(frame.head, fields.channel.size());
    frame.head.append(fields.channel);
  }
  put_double(frame.head, 2, fields.start_time_s);
  put_double(frame.head, 3, fields.dt_s);
  put_int64(frame.head, 4, fields.first_index);
  if (fields.value_count > 0) {
    put_tag(frame.head, 5, kLengthDelimited);
    put_varint(frame.head, static_cast<std::uint64_t>(fields.value_count) * 8);
  }
  if (fields.last) {
    put_tag(frame.tail, 6, kVarint);
    put_varint(frame.tail, 1);
  }
  put_int64(frame.tail, 7, fields.total_samples);
  return frame;
}

}  // namespace basintwin::server
