#include "server/storage/channel.hpp"

#include <bit>
#include <cstring>
#include <stdexcept>

namespace basintwin::server {

std::vector<std::uint8_t> encode_float64_le(std::span<const double> values) {
  std::vector<std::uint8_t> bytes(values.size() * 8);
  for (std::size_t i = 0; i < values.size(); ++i) {
    const auto bits = std::bit_cast<std::uint64_t>(values[i]);
    for (int b = 0; b < 8; ++b) bytes[i * 8 + b] = static_cast<std::uint8_t>(bits >> (8 * b));
  }
  return bytes;
}

void append_decoded_float64_le(std::span<const std::uint8_t> bytes, std::vector<double>& out) {
  if (bytes.size() % 8 != 0) {
    throw std::runtime_error("channel data of " + std::to_string(bytes.size()) +
                             " bytes is not a whole number of float64 samples");
  }
  const std::size_t count = bytes.size() / 8;
  out.reserve(out.size() + count);
  for (std::size_t i = 0; i < count; ++i) {
    std::uint64_t bits = 0;
    for (int b = 0; b < 8; ++b) bits |= static_cast<std::uint64_t>(bytes[i * 8 + b]) << (8 * b);
    out.push_back(std::bit_cast<double>(bits));
  }
}

std::vector<double> decode_float64_le(std::span<const std::uint8_t> bytes) {
  std::vector<double> out;
  append_decoded_float64_le(bytes, out);
  return out;
}

void ChannelChecksum::update(std::span<const std::uint8_t> bytes) {
  constexpr std::uint64_t kFnvPrime = 0x100000001b3ULL;
  for (const std::uint8_t byte : bytes) {
    state_ ^= byte;
    state_ *= kFnvPrime;
  }
}

std::string ChannelChecksum::hex() const {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out(16, '0');
  for (int i = 0; i < 16; ++i) out[15 - i] = kDigits[(state_ >> (4 * i)) & 0xF];
  return out;
}

}  // namespace basintwin::server
