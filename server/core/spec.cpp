#include "server/core/spec.hpp"

#include <openssl/evp.h>
#include <openssl/sha.h>

#include <cmath>
#include <cstdint>
#include <stdexcept>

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
  unsigned char digest[SHA256_DIGEST_LENGTH];
  // OpenSSL's one-shot EVP digest (FIPS 180-4 SHA-256); it fails only when out of memory.
  unsigned int length = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), digest, &length, EVP_sha256(), nullptr) != 1 ||
      length != SHA256_DIGEST_LENGTH) {
    throw std::runtime_error("sha256: OpenSSL's EVP_Digest failed");
  }
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  out.reserve(2 * SHA256_DIGEST_LENGTH);
  for (const unsigned char byte : digest) {
    out += kDigits[byte >> 4];
    out += kDigits[byte & 0xF];
  }
  return out;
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
