// Reading floater definitions from JSON (schema in docs/floater.md). Every problem is
// reported with the field's JSON path, the value found and what is allowed; unknown fields
// are errors. A definition may be written at prototype scale with a "scale" block, and is
// then Froude-scaled on reading (lengths 1/lambda, masses (rho_m / rho_p) / lambda^3, ...).
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

#include "engine/floaters/floater_spec.hpp"

namespace basintwin::floaters {

struct FloaterParseResult {
  std::optional<FloaterSpec> value;  // set when errors is empty
  std::vector<std::string> errors;   // "floater.mass.mass = -1 is not allowed: must be > 0 kg"
  bool ok() const { return errors.empty() && value.has_value(); }
  std::string message() const;  // all errors, one per line
};

// `path` prefixes the field names in messages (e.g. "floater" inside a case).
FloaterParseResult parse_floater(const nlohmann::json& doc, const std::string& path = "floater");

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
