// Shared by the fuzz targets: a failed property aborts with a message (libFuzzer and the
// standalone driver both report an abort with the input that caused it), and a small reader
// that turns the fuzzer's bytes into numbers and choices.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

namespace basintwin::fuzz {

[[noreturn]] inline void fail(const std::string& what) {
  std::fprintf(stderr, "fuzz property violated: %s\n", what.c_str());
  std::abort();
}

inline void require(bool ok, const std::string& what) {
  if (!ok) fail(what);
}

// Consumes the input from the front; past the end every read gives zeros.
class ByteReader {
 public:
  ByteReader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  std::uint8_t byte() { return pos_ < size_ ? data_[pos_++] : 0; }
  std::uint16_t u16() { return static_cast<std::uint16_t>(byte() | (byte() << 8)); }
  // An integer in [lo, hi].
  std::size_t range(std::size_t lo, std::size_t hi) { return lo + u16() % (hi - lo + 1); }
  // The next 8 bytes as a double: every bit pattern, NaN, infinities and subnormals included.
  double raw_double() {
    std::uint64_t bits = 0;
    for (int i = 0; i < 8; ++i) bits |= static_cast<std::uint64_t>(byte()) << (8 * i);
    double v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  // A tame value in [-scale, scale] from two bytes.
  double tame(double scale) { return scale * (static_cast<double>(u16()) / 32767.5 - 1.0); }
  bool flag() { return (byte() & 1) != 0; }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

}  // namespace basintwin::fuzz
