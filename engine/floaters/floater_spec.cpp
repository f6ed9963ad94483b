#include "engine/floaters/floater_spec.hpp"

#include <set>

namespace basintwin::floaters {

std::vector<std::string> validation_errors(const FloaterSpec& spec) {
  std::vector<std::string> errors;
  if (auto e = body::validation_error(spec.body)) errors.push_back(*e);
  if (spec.members.empty() && spec.plates.empty()) {
    errors.push_back("members: empty is not allowed: a floater needs at least one member");
  }
  for (std::size_t i = 0; i < spec.members.size(); ++i) {
    if (auto e = hydro::validation_error(spec.members[i], "members[" + std::to_string(i) + "]"))
      errors.push_back(*e);
  }
  for (std::size_t i = 0; i < spec.plates.size(); ++i) {
    if (auto e = hydro::validation_error(spec.plates[i], "heave_plates[" + std::to_string(i) + "]"))
      errors.push_back(*e);
  }
  std::set<std::string> names;
  for (std::size_t i = 0; i < spec.lines.size(); ++i) {
    const auto& l = spec.lines[i];
    const std::string what = "mooring.lines[" + std::to_string(i) + "]";
    if (l.name.empty() || !names.insert(l.name).second) {
      errors.push_back(what + ".name = \"" + l.name +
                       "\" is not allowed: must be non-empty and unique");
    }
    if (!l.fairlead.allFinite() || !l.anchor_offset.allFinite()) {
      errors.push_back(what + ": anchor and fairlead must be finite [m]");
    }
    if (auto e = mooring::validation_error(l.line)) errors.push_back(what + ": " + *e);
  }
  return errors;
}

}  // namespace basintwin::floaters
