// One uniformly sampled time series, as the engine produces it and as the store keeps it,
// and the codec that turns its samples into the stored bytes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace basintwin::server {

// A channel: name as in docs/conventions.md ("eta.WG3", "surge", "tension.ML1.odd"),
// time of the first sample [s], sample interval dt [s] (> 0) and the samples in the
// channel's unit.
struct Channel {
  std::string name;
  double start_time = 0.0;
  double dt = 0.0;
  std::vector<double> values;
};

// Samples as stored: IEEE-754 float64, little-endian, 8 bytes each, whatever the host.
std::vector<std::uint8_t> encode_float64_le(std::span<const double> values);
// The inverse of encode_float64_le; bytes.size() must be a multiple of 8.
std::vector<double> decode_float64_le(std::span<const std::uint8_t> bytes);
// Appends the decoded samples to out.
void append_decoded_float64_le(std::span<const std::uint8_t> bytes, std::vector<double>& out);

// FNV-1a 64-bit hash of the encoded samples, in stored order, as 16 lowercase hex digits.
// Detects torn or altered channel data on read (it is not a cryptographic hash).
class ChannelChecksum {
 public:
  void update(std::span<const std::uint8_t> bytes);
  std::string hex() const;
  // The hash itself (hex() is its 16 digits).
  std::uint64_t value() const { return state_; }

 private:
  std::uint64_t state_ = 0xcbf29ce484222325ULL;  // FNV-1a 64 offset basis
};

// The ChannelChecksum of each of `inputs`, the same values as one ChannelChecksum per input,
// computed several inputs at a time: each input's FNV-1a is one serial chain of an xor and
// a multiply per byte (about 4 cycles a byte on one input), so independent inputs hashed in
// the same loop keep the multiplier busy instead of waiting on one chain (about 1 cycle a
// byte for four).
std::vector<std::uint64_t> channel_checksums(std::span<const std::span<const std::uint8_t>> inputs);

// A checksum value as ChannelChecksum::hex() gives it: 16 lowercase hex digits.
std::string checksum_hex(std::uint64_t value);

}  // namespace basintwin::server
