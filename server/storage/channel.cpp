#include "server/storage/channel.hpp"

#include <algorithm>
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

namespace {

constexpr std::uint64_t kFnvOffsetBasis = 0xcbf29ce484222325ULL;
constexpr std::uint64_t kFnvPrime = 0x100000001b3ULL;

std::uint64_t fnv1a(std::uint64_t state, std::span<const std::uint8_t> bytes) {
  for (const std::uint8_t byte : bytes) {
    state ^= byte;
    state *= kFnvPrime;
  }
  return state;
}

}  // namespace

void ChannelChecksum::update(std::span<const std::uint8_t> bytes) { state_ = fnv1a(state_, bytes); }

std::string ChannelChecksum::hex() const { return checksum_hex(state_); }

std::string checksum_hex(std::uint64_t value) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out(16, '0');
  for (int i = 0; i < 16; ++i) out[15 - i] = kDigits[(value >> (4 * i)) & 0xF];
  return out;
}

std::vector<std::uint64_t> channel_checksums(
    std::span<const std::span<const std::uint8_t>> inputs) {
  std::vector<std::uint64_t> out(inputs.size(), kFnvOffsetBasis);
  constexpr std::size_t kLanes = 4;
  std::size_t first = 0;
  for (; first + kLanes <= inputs.size(); first += kLanes) {
    // The four inputs' common length in lockstep (four independent chains), then each one's
    // rest on its own.
    const std::uint8_t* data[kLanes];
    std::size_t common = inputs[first].size();
    for (std::size_t lane = 0; lane < kLanes; ++lane) {
      data[lane] = inputs[first + lane].data();
      common = std::min(common, inputs[first + lane].size());
    }
    std::uint64_t h0 = kFnvOffsetBasis, h1 = kFnvOffsetBasis, h2 = kFnvOffsetBasis,
                  h3 = kFnvOffsetBasis;
    for (std::size_t i = 0; i < common; ++i) {
      h0 = (h0 ^ data[0][i]) * kFnvPrime;
      h1 = (h1 ^ data[1][i]) * kFnvPrime;
      h2 = (h2 ^ data[2][i]) * kFnvPrime;
      h3 = (h3 ^ data[3][i]) * kFnvPrime;
    }
    const std::uint64_t lanes[kLanes] = {h0, h1, h2, h3};
    for (std::size_t lane = 0; lane < kLanes; ++lane) {
      out[first + lane] = fnv1a(lanes[lane], inputs[first + lane].subspan(common));
    }
  }
  for (; first < inputs.size(); ++first) out[first] = fnv1a(kFnvOffsetBasis, inputs[first]);
  return out;
}

}  // namespace basintwin::server
