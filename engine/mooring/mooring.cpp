#include "engine/mooring/mooring.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

namespace basintwin::mooring {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Mooring::Mooring(std::vector<AttachedLine> lines, Environment environment,
                 LineSolverOptions options) {
  std::set<std::string> seen;
  lines_.reserve(lines.size());
  for (std::size_t i = 0; i < lines.size(); ++i) {
    AttachedLine& spec = lines[i];
    std::string name = spec.name.empty() ? "ML" + std::to_string(i + 1) : spec.name;
    if (!seen.insert(name).second) {
      throw std::invalid_argument("mooring: line name \"" + name +
                                  "\" is used twice; names must be unique");
    }
    if (!spec.fairlead.allFinite()) {
      throw std::invalid_argument("mooring: line " + name + ": fairlead must be finite [m]");
    }
    try {
      lines_.emplace_back(spec.line, environment, options);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("mooring: line " + name + ": " + e.what());
    }
    fairleads_.push_back(spec.fairlead);
    names_.push_back(std::move(name));
  }
}

LineInputs Mooring::fairlead_inputs(std::size_t i, const BodyPose& pose,
                                    const BodyVelocity& velocity) const {
  const Vector3d arm = pose.rotation * fairleads_.at(i);
  LineInputs in;
  in.fairlead_position = pose.position + arm;
  in.fairlead_velocity = velocity.linear + velocity.angular.cross(arm);
  return in;
}

MooringLoads Mooring::collect(const BodyPose& pose, const std::vector<LineOutputs>& outs) const {
  MooringLoads loads;
  loads.tensions.reserve(outs.size());
  for (std::size_t i = 0; i < outs.size(); ++i) {
    const Vector3d arm = pose.rotation * fairleads_[i];
    loads.force += outs[i].fairlead_force;
    loads.moment += arm.cross(outs[i].fairlead_force);
    loads.tensions.push_back(outs[i].fairlead_tension);
  }
  return loads;
}

std::string Mooring::static_failure(std::size_t i, const StaticSummary& s,
                                    const Vector3d& fairlead) const {
  // A refusal names the field (its message starts with "length = "); any other failure
  // gives the length and the span beside the solver's message.
  const LineParams& p = lines_[i].params();
  const std::string field = "mooring.lines[" + std::to_string(i) + "].";
  std::ostringstream msg;
  msg << "line " << names_[i] << ": ";
  if (s.refused) {
    msg << field << s.message;
  } else {
    msg << s.message << " (" << field << "length = " << p.length << " m, spring_length "
        << p.spring_length << " m, anchor to fairlead " << (fairlead - p.anchor).norm() << " m)";
  }
  return msg.str();
}

MooringStaticSummary Mooring::solve_static(const BodyPose& pose) {
  MooringStaticSummary summary;
  summary.converged = true;
  for (std::size_t i = 0; i < lines_.size(); ++i) {
    const Vector3d fair = fairlead_inputs(i, pose).fairlead_position;
    StaticSummary s = lines_[i].solve_static(fair);
    if (!s.converged && summary.converged) {
      summary.converged = false;
      summary.message = static_failure(i, s, fair);
    }
    summary.lines.push_back(std::move(s));
  }
  return summary;
}

MooringLoads Mooring::step(const BodyPose& pose, const BodyVelocity& velocity, double dt) {
  std::vector<LineOutputs> outs;
  outs.reserve(lines_.size());
  for (std::size_t i = 0; i < lines_.size(); ++i) {
    try {
      outs.push_back(lines_[i].step(fairlead_inputs(i, pose, velocity), dt));
    } catch (const std::runtime_error& e) {
      throw std::runtime_error("line " + names_[i] + ": " + e.what());
    }
  }
  return collect(pose, outs);
}

MooringLoads Mooring::loads(const BodyPose& pose, const BodyVelocity& velocity) const {
  // collect() without the lines' node copies: only the fairlead forces are needed.
  MooringLoads loads;
  loads.tensions.reserve(lines_.size());
  for (std::size_t i = 0; i < lines_.size(); ++i) {
    const Vector3d f = lines_[i].fairlead_force(fairlead_inputs(i, pose, velocity));
    const Vector3d arm = pose.rotation * fairleads_[i];
    loads.force += f;
    loads.moment += arm.cross(f);
    loads.tensions.push_back(f.norm());
  }
  return loads;
}

MooringLoads Mooring::static_loads(const BodyPose& pose) const {
  std::vector<LineOutputs> outs;
  outs.reserve(lines_.size());
  for (std::size_t i = 0; i < lines_.size(); ++i) {
    Line copy = lines_[i];
    const LineInputs in = fairlead_inputs(i, pose);
    const StaticSummary s = copy.solve_static(in.fairlead_position);
    if (!s.converged)
      throw std::runtime_error("mooring: " + static_failure(i, s, in.fairlead_position));
    outs.push_back(copy.outputs(in));
  }
  return collect(pose, outs);
}

Eigen::Matrix<double, 6, 6> Mooring::stiffness_matrix(const BodyPose& pose, double dx,
                                                      double dtheta) const {
  if (!(std::isfinite(dx) && dx > 0.0))
    throw std::invalid_argument("mooring stiffness_matrix: dx = " + std::to_string(dx) +
                                " is invalid; allowed: finite and > 0 [m]");
  if (!(std::isfinite(dtheta) && dtheta > 0.0))
    throw std::invalid_argument("mooring stiffness_matrix: dtheta = " + std::to_string(dtheta) +
                                " is invalid; allowed: finite and > 0 [rad]");
  Eigen::Matrix<double, 6, 6> k;
  auto perturbed = [&](int dof, double sign) {
    BodyPose p = pose;
    if (dof < 3) {
      p.position[dof] += sign * dx;
    } else {
      p.rotation = Eigen::AngleAxisd(sign * dtheta, Vector3d::Unit(dof - 3)).toRotationMatrix() *
                   pose.rotation;
    }
    const MooringLoads l = static_loads(p);
    Eigen::Matrix<double, 6, 1> v;
    v << l.force, l.moment;
    return v;
  };
  for (int dof = 0; dof < 6; ++dof) {
    const double h = dof < 3 ? dx : dtheta;
    k.col(dof) = -(perturbed(dof, 1.0) - perturbed(dof, -1.0)) / (2.0 * h);
  }
  return k;
}

std::vector<std::string> Mooring::tension_channels() const {
  std::vector<std::string> out;
  out.reserve(names_.size());
  for (const auto& n : names_) out.push_back("tension." + n);
  return out;
}

}  // namespace basintwin::mooring
