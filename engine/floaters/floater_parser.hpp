// Reading floater definitions from JSON (schema in docs/floater.md) with the engine's JSON
// reader (engine/io/json_reader.hpp). Every problem is a FieldError naming the field's JSON
// path, the value found and what is allowed; unknown fields are errors; all problems of a
// definition are reported together. A definition may be written at prototype scale with a "scale"
// block, and is then Froude-scaled on reading (lengths 1/lambda, masses (rho_m / rho_p) / lambda^3,
// ...).
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

#include "engine/floaters/floater_spec.hpp"
#include "engine/io/json_reader.hpp"

namespace basintwin::floaters {

// errors: "floater.mass.mass = -1 is not allowed: must be > 0 kg", ...
using FloaterParseResult = io::ParseResult<FloaterSpec>;

// `path` prefixes the field names in messages (e.g. "floater" inside a case). `prior` are
// errors already known (a NaN in the text: io::parse_json_text); they lead the result's
// errors, their fields are not reported again, and the value is set when no error was added
// to them.
FloaterParseResult parse_floater(const nlohmann::json& doc, const std::string& path = "floater",
                                 const std::vector<io::FieldError>& prior = {});

// Froude scale factors from prototype to model for a length ratio lambda (> 1 shrinks) and
// the water densities: what a quantity of each kind is multiplied by.
struct FroudeScale {
  double lambda = 1.0;         // prototype length / model length [-]
  double density_ratio = 1.0;  // rho_model / rho_prototype [-]
  double length() const { return 1.0 / lambda; }
  double time() const;             // lambda^-1/2
  double velocity() const;         // lambda^-1/2
  double mass() const;             // ratio lambda^-3
  double force() const;            // ratio lambda^-3
  double moment() const;           // ratio lambda^-4
  double inertia() const;          // ratio lambda^-5
  double mass_per_length() const;  // ratio lambda^-2
  double stiffness() const;        // N/m: ratio lambda^-2
};

// The canonical JSON of a resolved floater (model scale, every field explicit).
nlohmann::json to_json(const FloaterSpec& spec);

}  // namespace basintwin::floaters
