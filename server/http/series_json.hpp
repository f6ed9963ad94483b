// The JSON of a stored channel as the HTTP series routes answer it: the JSON mapping of one
// basintwin.v1.SeriesChunk holding every sample (protobuf's field names and order, int64 as
// strings, NaN and infinities as "NaN", "Infinity", "-Infinity", every primitive field
// printed), written directly. protobuf's JSON printer took about 10 ms of server CPU per
// 12,001-sample channel, most of it formatting the doubles; here each double is the shortest
// text that reads back to the same bits (std::to_chars), so a reader gets the stored samples
// exactly, as from protobuf's text (the digits may differ where protobuf's are longer).
#pragma once

#include <string>

#include "server/storage/channel.hpp"

namespace basintwin::server {

// Appends {"channel":..., "startTimeS":..., "dtS":..., "firstIndex":"0", "values":[...],
// "last":true, "totalSamples":"N"} to `out`.
void append_series_chunk_json(std::string& out, const Channel& channel);

// One double as protobuf's JSON mapping writes it: a number, or "NaN", "Infinity",
// "-Infinity" as strings.
void append_json_double(std::string& out, double value);

}  // namespace basintwin::server
