#include "engine/hydro/members.hpp"

#include <cmath>
#include <sstream>

namespace basintwin::hydro {
namespace {

std::optional<std::string> bad(const std::string& what, const std::string& field, double value,
                               const std::string& allowed) {
  std::ostringstream s;
  s << what << "." << field << " = " << value << " is not allowed: " << allowed;
  return s.str();
}

std::optional<std::string> non_negative(const std::string& what, const std::string& field,
                                        double v) {
  if (!(v >= 0.0) || !std::isfinite(v)) return bad(what, field, v, "must be finite and >= 0");
  return std::nullopt;
}

}  // namespace

std::optional<std::string> validation_error(const MemberParams& m, const std::string& what) {
  if (!m.end_a.allFinite() || !m.end_b.allFinite()) return what + ": end points must be finite [m]";
  const double length = (m.end_b - m.end_a).norm();
  if (!(length > 1e-9)) return bad(what, "length |end_b - end_a|", length, "must be > 0 m");
  if (!(m.diameter > 0.0) || !std::isfinite(m.diameter))
    return bad(what, "diameter", m.diameter, "must be > 0 m");
  if (!(m.strip_length > 0.0) || !std::isfinite(m.strip_length)) {
    return bad(what, "strip_length", m.strip_length, "must be > 0 m");
  }
  for (auto [field, v] : {std::pair{"cd", m.drag},
                          {"ca", m.added_mass},
                          {"cp", m.pressure},
                          {"axial_cd", m.axial_drag},
                          {"axial_ca", m.axial_added_mass}}) {
    if (auto e = non_negative(what, field, v)) return e;
  }
  return std::nullopt;
}

std::optional<std::string> validation_error(const HeavePlateParams& p, const std::string& what) {
  if (!p.center.allFinite()) return what + ": center must be finite [m]";
  if (!p.axis.allFinite() || p.axis.norm() < 1e-9)
    return what + ": axis must be a finite non-zero vector";
  if (!(p.diameter > 0.0) || !std::isfinite(p.diameter))
    return bad(what, "diameter", p.diameter, "must be > 0 m");
  for (auto [field, v] : {std::pair{"thickness", p.thickness},
                          {"axial_cd", p.axial_drag},
                          {"axial_ca", p.axial_added_mass}}) {
    if (auto e = non_negative(what, field, v)) return e;
  }
  return std::nullopt;
}

}  // namespace basintwin::hydro
