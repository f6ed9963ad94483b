// Case specs as the service handles them: parsing, the canonical text that identifies a
// spec (for result reuse), its SHA-256, and the few fields the service itself edits to
// make phase twins and sweep variants.
//
// The service knows nothing else of the case schema (docs/cases.md): every field it reads
// or writes is one JSON pointer in SpecFields (the schema's paths), so following a schema
// change is an edit in this one place. Messages name a field by its dotted path
// ("wave.tp"), as the case parser does.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <string_view>

#include "server/core/interfaces.hpp"

namespace basintwin::server {

struct SpecFields {
  // Catalogue or user name of the case [-], e.g. "F14".
  static constexpr std::string_view kCaseName = "/name";
  // Phase shift psi of the paddle signal [deg], 0 = crest-focused, 180 = trough-focused.
  static constexpr std::string_view kPhase = "/wave/phase_deg";
  // Linear focus amplitude A [m]; the steepness sweep scales it.
  static constexpr std::string_view kFocusAmplitude = "/wave/focus_amplitude";
  // Standard deviation of the directional spreading sigma_theta [deg].
  static constexpr std::string_view kSpreading = "/wave/spreading_deg";
  // Spectral peak period Tp [s].
  static constexpr std::string_view kTp = "/wave/tp";
};

// Parses a spec; a spec must be a JSON object. Throws ServiceError(kInvalidArgument) naming
// `field` (the request field that carried it) and where the text is wrong.
nlohmann::json parse_spec(const std::string& text, std::string_view field);

// The canonical text: object keys sorted, no whitespace, numbers with an integral value
// written as integers (so 2.0 and 2 are the same spec), everything else as parsed.
std::string canonical_json(const nlohmann::json& spec);

// SHA-256 of the bytes, as 64 lowercase hex digits (FIPS 180-4, computed by OpenSSL).
std::string sha256_hex(std::string_view bytes);

// The case name at SpecFields::kCaseName, or `fallback` when absent or not a string.
std::string case_name_of(const nlohmann::json& spec, const std::string& fallback = "custom");

// The phase at SpecFields::kPhase [deg] brought into [0, 360), 0 when absent. Throws
// kInvalidArgument when it is not a number in (-360, 360).
double phase_of(const nlohmann::json& spec);

// Sets the phase shift psi [deg] of a spec (the phase twin of a base case).
void apply_phase(nlohmann::json& spec, double phase_deg);

// The quantities a sweep varies.
enum class SweepParameter {
  kSteepnessScale,  // multiplies the focus amplitude A by the value [-] (> 0)
  kSpreadingDeg,    // sets sigma_theta [deg], in [0, 90)
  kTp,              // sets Tp [s] (> 0)
};
std::string_view to_string(SweepParameter parameter);

// The dotted path of a SpecFields pointer: "/wave/tp" -> "wave.tp".
std::string field_path(std::string_view pointer);

// The edit one sweep value makes to a base spec (pointer, value, origin = `field`); the
// steepness scale multiplies the base's focus amplitude. Throws as apply_sweep_value.
SpecEdit sweep_edit(const nlohmann::json& base, SweepParameter parameter, double value,
                    std::string_view field);

// The edit that sets the phase shift psi [deg] (a phase twin); origin "phases_deg". Throws
// kInvalidArgument outside [0, 360).
SpecEdit phase_edit(double phase_deg);

// Applies one sweep value to a spec. Throws kInvalidArgument naming `field` (e.g.
// "steepness_scales[2]") when the value is out of range, or when the steepness sweep meets
// a spec without a numeric focus amplitude.
void apply_sweep_value(nlohmann::json& spec, SweepParameter parameter, double value,
                       std::string_view field);

}  // namespace basintwin::server
