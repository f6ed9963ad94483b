#include "engine/floaters/floater_spec.hpp"

#include <set>

namespace basintwin::floaters {
namespace {

// Where in the definition a body rule's numbers are: body::validation_error names the body's
// parameters ("body.inertia ..."), which the definition writes under "mass", "reference_point"
// and "damping".
std::string body_field(const std::string& message) {
  for (const auto& [prefix, field] : {std::pair<const char*, const char*>{"body.mass", "mass.mass"},
                                      {"body.cog", "mass.cog"},
                                      {"body.inertia", "mass.inertia"},
                                      {"body.reference_point", "reference_point"},
                                      {"body.linear_damping", "damping.linear"},
                                      {"body.quadratic_damping", "damping.quadratic"},
                                      {"body damping", "damping"}}) {
    if (message.rfind(prefix, 0) == 0) return field;
  }
  return "mass";
}

io::FieldError rule(std::string field, std::string message) {
  return {std::move(field), "", std::move(message), io::FieldError::Kind::kRule};
}

}  // namespace

std::vector<io::FieldError> validation_errors(const FloaterSpec& spec) {
  std::vector<io::FieldError> errors;
  if (auto e = body::validation_error(spec.body)) errors.push_back(rule(body_field(*e), *e));
  if (spec.members.empty() && spec.plates.empty()) {
    errors.push_back({"members", "[]", "a floater needs at least one member (or heave plate)"});
  }
  for (std::size_t i = 0; i < spec.members.size(); ++i) {
    const std::string what = "members[" + std::to_string(i) + "]";
    if (auto e = hydro::validation_error(spec.members[i], what)) errors.push_back(rule(what, *e));
  }
  for (std::size_t i = 0; i < spec.plates.size(); ++i) {
    const std::string what = "heave_plates[" + std::to_string(i) + "]";
    if (auto e = hydro::validation_error(spec.plates[i], what)) errors.push_back(rule(what, *e));
  }
  std::set<std::string> names;
  for (std::size_t i = 0; i < spec.lines.size(); ++i) {
    const auto& l = spec.lines[i];
    const std::string what = "mooring.lines[" + std::to_string(i) + "]";
    if (l.name.empty() || !names.insert(l.name).second) {
      errors.push_back({what + ".name", "\"" + l.name + "\"", "must be non-empty and unique"});
    }
    if (!l.fairlead.allFinite() || !l.anchor_offset.allFinite()) {
      errors.push_back(rule(what, "anchor and fairlead must be finite [m]"));
    }
    if (auto e = mooring::validation_error(l.line)) errors.push_back(rule(what, *e));
  }
  return errors;
}

std::string validation_message(const FloaterSpec& spec) {
  return io::messages(validation_errors(spec));
}

}  // namespace basintwin::floaters
