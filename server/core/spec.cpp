#include "server/core/spec.hpp"

#include <array>
#include <cmath>
#include <cstdint>

#include "server/core/errors.hpp"

namespace basintwin::server {

namespace {

using nlohmann::json;

// Largest magnitude below which every integer is exactly representable in a double (2^53).
constexpr double kExactIntegerLimit = 9007199254740992.0;

json normalised(const json& value) {
  if (value.is_object()) {
    json out = json::object();
    for (const auto& [key, item] : value.items()) out[key] = normalised(item);
    return out;
  }
  if (value.is_array()) {
    json out = json::array();
    for (const auto& item : value) out.push_back(normalised(item));
    return out;
  }
  if (value.is_number_float()) {
    const double x = value.get<double>();
    if (std::isfinite(x) && x == std::trunc(x) && std::abs(x) < kExactIntegerLimit) {
      return json(static_cast<std::int64_t>(x));
    }
  }
  return value;
}

json::json_pointer pointer(std::string_view text) { return json::json_pointer(std::string(text)); }

// SHA-256 (FIPS 180-4), one block at a time.
class Sha256 {
 public:
  void update(std::string_view data) {
    for (const char c : data) {
      block_[fill_++] = static_cast<std::uint8_t>(c);
      if (fill_ == 64) {
        compress();
        fill_ = 0;
      }
    }
    bits_ += static_cast<std::uint64_t>(data.size()) * 8;
  }

  std::string hex() {
    const std::uint64_t bits = bits_;
    block_[fill_++] = 0x80;
    if (fill_ > 56) {
      while (fill_ < 64) block_[fill_++] = 0;
      compress();
      fill_ = 0;
    }
    while (fill_ < 56) block_[fill_++] = 0;
    for (int i = 7; i >= 0; --i) block_[fill_++] = static_cast<std::uint8_t>(bits >> (8 * i));
    compress();
    static constexpr char kDigits[] = "0123456789abcdef";
    std::string out;
    for (const std::uint32_t word : state_) {
      for (int shift = 28; shift >= 0; shift -= 4) out += kDigits[(word >> shift) & 0xF];
    }
    return out;
  }

 private:
  static std::uint32_t rotr(std::uint32_t x, int n) { return (x >> n) | (x << (32 - n)); }

  void compress() {
    static constexpr std::array<std::uint32_t, 64> k{
        0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4,
        0xab1c5ed5, 0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe,
        0x9bdc06a7, 0xc19bf174, 0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f,
        0x4a7484aa, 0x5cb0a9dc, 0x76f988da, 0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7,
        0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967, 0x27b70a85, 0x2e1b2138, 0x4d2c6dfc,
        0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85, 0xa2bfe8a1, 0xa81a664b,
        0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070, 0x19a4c116,
        0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
        0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7,
        0xc67178f2};
    std::array<std::uint32_t, 64> w{};
    for (int i = 0; i < 16; ++i) {
      w[i] = (std::uint32_t{block_[4 * i]} << 24) | (std::uint32_t{block_[4 * i + 1]} << 16) |
             (std::uint32_t{block_[4 * i + 2]} << 8) | std::uint32_t{block_[4 * i + 3]};
    }
    for (int i = 16; i < 64; ++i) {
      const std::uint32_t s0 = rotr(w[i - 15], 7) ^ rotr(w[i - 15], 18) ^ (w[i - 15] >> 3);
      const std::uint32_t s1 = rotr(w[i - 2], 17) ^ rotr(w[i - 2], 19) ^ (w[i - 2] >> 10);
      w[i] = w[i - 16] + s0 + w[i - 7] + s1;
    }
    auto [a, b, c, d, e, f, g, h] = state_;
    for (int i = 0; i < 64; ++i) {
      const std::uint32_t s1 = rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25);
      const std::uint32_t ch = (e & f) ^ (~e & g);
      const std::uint32_t t1 = h + s1 + ch + k[i] + w[i];
      const std::uint32_t s0 = rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22);
      const std::uint32_t maj = (a & b) ^ (a & c) ^ (b & c);
      const std::uint32_t t2 = s0 + maj;
      h = g;
      g = f;
      f = e;
      e = d + t1;
      d = c;
      c = b;
      b = a;
      a = t1 + t2;
    }
    const std::array<std::uint32_t, 8> add{a, b, c, d, e, f, g, h};
    for (int i = 0; i < 8; ++i) state_[i] += add[i];
  }

  std::array<std::uint32_t, 8> state_{0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                                      0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  std::array<std::uint8_t, 64> block_{};
  int fill_ = 0;
  std::uint64_t bits_ = 0;
};

}  // namespace

json parse_spec(const std::string& text, std::string_view field) {
  json spec;
  try {
    spec = json::parse(text);
  } catch (const json::exception& e) {  // parse_error, or out_of_range for a number like 1e999
    throw invalid_argument(field, "'" + text.substr(0, 60) + (text.size() > 60 ? "...'" : "'"),
                           std::string("must be a JSON object; ") + e.what());
  }
  if (!spec.is_object()) {
    throw invalid_argument(field, spec.dump().substr(0, 60),
                           std::string("must be a JSON object, not ") + spec.type_name());
  }
  return spec;
}

std::string canonical_json(const json& spec) { return normalised(spec).dump(); }

std::string sha256_hex(std::string_view bytes) {
  Sha256 hash;
  hash.update(bytes);
  return hash.hex();
}

std::string case_name_of(const json& spec, const std::string& fallback) {
  const auto where = pointer(SpecFields::kCaseName);
  if (spec.contains(where) && spec.at(where).is_string()) return spec.at(where).get<std::string>();
  return fallback;
}

double phase_of(const json& spec) {
  const auto where = pointer(SpecFields::kPhase);
  if (!spec.contains(where)) return 0.0;
  const json& value = spec.at(where);
  if (!value.is_number() || !(value.get<double>() > -360.0 && value.get<double>() < 360.0)) {
    throw invalid_argument(field_path(SpecFields::kPhase), value.dump(),
                           "must be a number of degrees in (-360, 360)");
  }
  const double phase = value.get<double>();
  return phase < 0.0 ? phase + 360.0 : phase;
}

void apply_phase(json& spec, double phase_deg) {
  if (!(phase_deg >= 0.0 && phase_deg < 360.0)) {
    throw invalid_argument("phases_deg", format_number(phase_deg), "must be in [0, 360)");
  }
  spec[pointer(SpecFields::kPhase)] = phase_deg;
}

std::string field_path(std::string_view pointer) {
  std::string path(pointer.substr(pointer.starts_with('/') ? 1 : 0));
  for (char& c : path) {
    if (c == '/') c = '.';
  }
  return path;
}

std::string_view to_string(SweepParameter parameter) {
  switch (parameter) {
    case SweepParameter::kSteepnessScale:
      return "steepness_scale";
    case SweepParameter::kSpreadingDeg:
      return "spreading_deg";
    case SweepParameter::kTp:
      return "tp_s";
  }
  return "unknown";
}

SpecEdit sweep_edit(const json& base, SweepParameter parameter, double value,
                    std::string_view field) {
  switch (parameter) {
    case SweepParameter::kSteepnessScale: {
      if (!(value > 0.0) || !std::isfinite(value)) {
        throw invalid_argument(field, format_number(value), "a steepness scale must be > 0");
      }
      const auto where = pointer(SpecFields::kFocusAmplitude);
      if (!base.contains(where) || !base.at(where).is_number()) {
        throw invalid_argument(field_path(SpecFields::kFocusAmplitude),
                               base.contains(where) ? base.at(where).dump() : "missing",
                               "the base spec needs a numeric focus amplitude [m] to sweep "
                               "the steepness");
      }
      return {std::string(SpecFields::kFocusAmplitude),
              json(base.at(where).get<double>() * value).dump(), std::string(field)};
    }
    case SweepParameter::kSpreadingDeg:
      if (!(value >= 0.0 && value < 90.0)) {
        throw invalid_argument(field, format_number(value),
                               "a spreading angle must be in [0, 90) deg");
      }
      return {std::string(SpecFields::kSpreading), json(value).dump(), std::string(field)};
    case SweepParameter::kTp:
      if (!(value > 0.0) || !std::isfinite(value)) {
        throw invalid_argument(field, format_number(value), "a peak period must be > 0 s");
      }
      return {std::string(SpecFields::kTp), json(value).dump(), std::string(field)};
  }
  throw invalid_argument(field, format_number(value), "an unknown sweep parameter");
}

SpecEdit phase_edit(double phase_deg) {
  if (!(phase_deg >= 0.0 && phase_deg < 360.0)) {
    throw invalid_argument("phases_deg", format_number(phase_deg), "must be in [0, 360)");
  }
  return {std::string(SpecFields::kPhase), json(phase_deg).dump(), "phases_deg"};
}

void apply_sweep_value(json& spec, SweepParameter parameter, double value, std::string_view field) {
  const SpecEdit edit = sweep_edit(spec, parameter, value, field);
  spec[pointer(edit.pointer)] = json::parse(edit.value_json);
}

}  // namespace basintwin::server
