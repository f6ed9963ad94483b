#include "engine/sim/mooring_stiffness.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "engine/hydro/morison.hpp"
#include "engine/sim/driver_run.hpp"

namespace basintwin::sim {

using body::Pose;
using body::Vector6d;
using Eigen::Vector3d;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
const char* kDofNames[6] = {"surge", "sway", "heave", "roll", "pitch", "yaw"};

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// The datum displaced by q_j = value (translations [m], rotations [rad]) about P.
Pose displaced(const Pose& datum, const Vector3d& ref, int dof, double value) {
  const Vector3d p = datum.to_basin(ref);
  Pose out = datum;
  if (dof < 3) {
    out.position[dof] += value;
    return out;
  }
  const Eigen::Quaterniond r(Eigen::AngleAxisd(value, Vector3d::Unit(dof - 3)));
  out.attitude = (r * datum.attitude).normalized();
  out.position = p - out.attitude * ref;
  return out;
}

Vector6d line_load(const mooring::Mooring& lines, const Pose& pose, const Vector3d& ref,
                   std::vector<double>* tensions, const std::string& where) {
  mooring::MooringLoads l;
  try {
    l = lines.static_loads({pose.position, pose.rotation()});
  } catch (const std::exception& e) {
    throw std::runtime_error("mooring stiffness: static lines at " + where + ": " + e.what());
  }
  if (tensions != nullptr) *tensions = l.tensions;
  const body::Wrench w = body::Wrench{l.force, l.moment}.about_shifted(pose.attitude * ref);
  return w.vector();
}

}  // namespace

void OffsetSweepOptions::validate() const {
  auto bad = [](const std::string& field, double v, const std::string& allowed) {
    throw std::invalid_argument(field + " = " + num(v) + " is not allowed: " + allowed);
  };
  for (double d : offsets_m) {
    if (!(std::abs(d) <= 1.0)) bad("offsets_m", d, "finite, |offset| <= 1 m");
  }
  for (double d : offsets_deg) {
    if (!(std::abs(d) <= 30.0)) bad("offsets_deg", d, "finite, |offset| <= 30 deg");
  }
  if (!(fd_step_m > 0.0 && fd_step_m <= 0.1)) bad("fd_step_m", fd_step_m, "0 < fd_step_m <= 0.1 m");
  if (!(fd_step_rad > 0.0 && fd_step_rad <= 0.1))
    bad("fd_step_rad", fd_step_rad, "0 < fd_step_rad <= 0.1 rad");
}

body::Matrix6d symmetric_stiffness(const MooringStiffness& k) {
  body::Matrix6d s = k.stiffness;
  s.bottomRightCorner<3, 3>() -= 0.5 * body::skew(k.datum_load.tail<3>());
  return s;
}

MooringStiffness mooring_stiffness(const cases::CaseSpec& spec,
                                   const floaters::FloaterSpec& floater,
                                   const OffsetSweepOptions& options,
                                   const CoupledOptions& coupled) {
  options.validate();
  coupled.validate();
  if (floater.lines.empty()) {
    throw std::invalid_argument("mooring stiffness: floater " + floater.id +
                                " has no mooring lines");
  }
  hydro::MorisonParams hp;
  hp.members = floater.members;
  hp.plates = floater.plates;
  const hydro::MorisonModel model(hp);
  mooring::Mooring lines = make_mooring(floater, spec.basin, hp.water_density, hp.gravity);
  MooringStiffness out;
  out.datum = driver_datum(spec, model, floater, &lines, coupled);
  out.lines = lines.names();
  const Vector3d ref = floater.body.reference_point;
  out.datum_load = line_load(lines, out.datum, ref, &out.pretensions, "the datum");
  for (int j = 0; j < 6; ++j) {
    const auto& offsets = j < 3 ? options.offsets_m : options.offsets_deg;
    for (double d : offsets) {
      StaticOffset s;
      s.dof = j;
      s.offset = d;
      const std::string where = std::string(kDofNames[j]) + " " + num(d) + (j < 3 ? " m" : " deg");
      s.load = line_load(lines, displaced(out.datum, ref, j, j < 3 ? d : d * kDeg), ref,
                         &s.tensions, where);
      s.restoring = s.load - out.datum_load;
      out.sweep.push_back(std::move(s));
    }
    const double h = j < 3 ? options.fd_step_m : options.fd_step_rad;
    const Vector6d plus =
        line_load(lines, displaced(out.datum, ref, j, h), ref, nullptr, kDofNames[j]);
    const Vector6d minus =
        line_load(lines, displaced(out.datum, ref, j, -h), ref, nullptr, kDofNames[j]);
    out.stiffness.col(j) = -(plus - minus) / (2.0 * h);
  }
  return out;
}

}  // namespace basintwin::sim
