// The built-in floaters (data/*.json, compiled into the library): tetrasub-1to40 and
// oc4-deepcwind-1to50 (docs/floater.md).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "engine/floaters/floater_spec.hpp"

namespace basintwin::floaters {

// Every built-in floater, parsed once. Throws std::runtime_error if a shipped file is invalid
// (a build defect, caught by the tests).
const std::vector<FloaterSpec>& builtin_floaters();

// nullptr when no built-in has this id.
const FloaterSpec* find_builtin_floater(const std::string& id);

// The JSON text of a built-in's data file, as shipped (components, names and notes kept);
// nullopt when no built-in has this id. Tools that edit a definition (calibration) start here.
std::optional<std::string> builtin_floater_text(const std::string& id);

// The built-in ids, comma-separated (for error messages).
std::string builtin_floater_ids();

}  // namespace basintwin::floaters
