// A floater definition: rigid-body mass properties, Morison members and heave plates, the
// motion reference point, user damping and the mooring lines (docs/floater.md). The
// built-ins live as JSON in data/ (docs/floater.md describes the schema); users may send
// their own object in a case. Coordinates are in the floater frame: origin on the tower
// axis at the still water level, x toward the beach (away from the wavemaker), z up.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "engine/body/rigid_body.hpp"
#include "engine/hydro/members.hpp"
#include "engine/io/json_reader.hpp"
#include "engine/mooring/line.hpp"

namespace basintwin::floaters {

// A mooring line of the floater. The anchor is given relative to the floater's mean position
// (the basin's floater position) horizontally, and on the bed of the case's basin unless
// anchor_z is set.
struct MooringLineSpec {
  std::string name;                                         // channel suffix: tension.<name>
  Eigen::Vector2d anchor_offset = Eigen::Vector2d::Zero();  // (dx, dy) from the floater [m]
  std::optional<double> anchor_z;  // anchor height z [m] (basin frame); none = on the bed
  Eigen::Vector3d fairlead = Eigen::Vector3d::Zero();  // floater frame [m]
  // Line properties (anchor and seabed depth are filled in from the case's basin).
  mooring::LineParams line;
};

struct FloaterSpec {
  std::string id;           // catalogue id, e.g. "tetrasub-1to40"
  std::string description;  // free text
  std::string source;       // where the numbers come from
  // Water depth the mooring was designed for [m] (documentation and checks; 0 = any).
  double design_depth = 0.0;
  // Mass, centre of gravity, inertia, reference point and user damping; the added-mass
  // matrix is assembled from the members at the run's static equilibrium.
  body::BodyParams body;
  std::vector<hydro::MemberParams> members;
  std::vector<hydro::HeavePlateParams> plates;
  std::vector<MooringLineSpec> lines;
};

// Every problem found, each naming the field of the definition ("members[2]",
// "mass.inertia", "mooring.lines[0]"; parse_floater prefixes the definition's own path) and
// what is allowed; empty when valid.
std::vector<io::FieldError> validation_errors(const FloaterSpec& spec);
// The same as text, one error per line; empty when valid.
std::string validation_message(const FloaterSpec& spec);

}  // namespace basintwin::floaters
