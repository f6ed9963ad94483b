#include "server/http/series_json.hpp"

#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>
#include <system_error>

namespace basintwin::server {

void append_json_double(std::string& out, double value) {
  if (std::isnan(value)) {
    out += "\"NaN\"";
    return;
  }
  if (std::isinf(value)) {
    out += value > 0 ? "\"Infinity\"" : "\"-Infinity\"";
    return;
  }
  char buffer[32];
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof buffer, value);
  // 32 characters hold any double's shortest form (at most 24).
  if (error != std::errc()) throw std::runtime_error("a double did not fit 32 characters");
  out.append(buffer, end);
}

void append_series_chunk_json(std::string& out, const Channel& channel) {
  out.reserve(out.size() + 128 + channel.values.size() * 24);
  out += "{\"channel\":";
  out += nlohmann::json(channel.name).dump();
  out += ",\"startTimeS\":";
  append_json_double(out, channel.start_time);
  out += ",\"dtS\":";
  append_json_double(out, channel.dt);
  out += ",\"firstIndex\":\"0\",\"values\":[";
  for (std::size_t i = 0; i < channel.values.size(); ++i) {
    if (i > 0) out += ',';
    append_json_double(out, channel.values[i]);
  }
  out += "],\"last\":true,\"totalSamples\":\"";
  out += std::to_string(channel.values.size());
  out += "\"}";
}

}  // namespace basintwin::server
