// basintwin.v1.SeriesChunk in its wire form around samples that are already stored bytes.
// A packed repeated double on the wire is the doubles' IEEE-754 little-endian bytes, which
// is how the store keeps a channel; so a stream can send a stored channel's bytes as they
// are, framed by a few header bytes before them and a few after, instead of decoding them
// into a message that the transport then serialises again. head + samples + tail is byte
// for byte what SeriesChunk::SerializeAsString() gives for the same fields (proto3: fields
// in number order, a field equal to zero left out, a double left out only when its bits are
// all zero), so a client cannot tell the difference (series_wire test).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace basintwin::server {

struct SeriesChunkFields {
  std::string_view channel;
  double start_time_s = 0.0;
  double dt_s = 0.0;
  std::int64_t first_index = 0;
  // Samples in this chunk (value_count * 8 bytes between head and tail).
  std::size_t value_count = 0;
  bool last = false;
  std::int64_t total_samples = 0;
};

struct SeriesChunkFrame {
  // Fields 1 to 4 and the tag and length of field 5 (values).
  std::string head;
  // Fields 6 and 7.
  std::string tail;
};

SeriesChunkFrame series_chunk_frame(const SeriesChunkFields& fields);

}  // namespace basintwin::server
