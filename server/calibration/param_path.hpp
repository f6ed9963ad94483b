// Parameter paths into a floater definition (docs/calibration.md, "Parameter paths"): a dotted
// path of object keys, each optionally followed by array indices, e.g.
//   members[front tank].cd   heave_plates[0].axial_cd   mass.components[2].cog[0]
//   damping.linear[4]   mooring.lines[ML1].anchor[0]   mooring.defaults.spring_stiffness
// An index is a number (0-based) or the `name` of an element of an array of objects. A path
// names one number of the JSON document; the calibration writes trial values there and
// re-reads the document with the floater reader, so every value is validated as usual.
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace basintwin::calibration {

struct PathStep {
  std::string key;                                            // object key
  std::vector<std::variant<std::size_t, std::string>> index;  // then these indices, in order
};

struct ParameterPath {
  std::string text;  // as written
  std::vector<PathStep> steps;
};

// Parses the text of a path; throws std::invalid_argument saying what is wrong with it.
ParameterPath parse_parameter_path(const std::string& text);

// The number the path names in doc; nullopt when the document leaves it out (a missing last
// key of an existing object, a field left to the reader's default, or a missing damping
// block). Throws std::invalid_argument naming the part of the path that does not resolve and
// what the document has there.
std::optional<double> read_parameter(const nlohmann::json& doc, const ParameterPath& path);

// Writes value at the path (creating a missing last key, and a missing damping block as six
// zeros); throws std::invalid_argument as read_parameter.
void write_parameter(nlohmann::json& doc, const ParameterPath& path, double value);

}  // namespace basintwin::calibration
