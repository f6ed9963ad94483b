// Static offset test of a floater's mooring (docs/drivers.md, "Static offset tests"): the
// lines' restoring load at a sweep of offsets in each degree of freedom, and the 6x6 mooring
// stiffness matrix about the static equilibrium, as a basin does it by pulling the model
// to measured offsets and reading the load cells.
//
// Datum: the static equilibrium of body and lines in the case's basin (the motions' zero), or
// the design pose when the case's driver.datum says "design" (driver_datum).
// An offset moves the motion reference point P by d along a basin axis (surge, sway, heave)
// or turns the body by an angle about a basin axis through P (roll, pitch, yaw); the lines
// are solved statically at each pose (Mooring::static_loads). Loads are the lines' total
// force on the body and its moment about the displaced P [N, N m], basin axes; the restoring
// load is that minus the datum's. The stiffness K_ij = -d load_i / d q_j is taken by central
// differences with steps fd_step_m and fd_step_rad.
//
// Symmetry: the lines are conservative, so K is symmetric except where rotations meet
// rotations: turning a body about fixed basin axes while its lines alone are not in
// equilibrium (their moment M0 about P at the datum is held by buoyancy) adds, per fairlead
// with arm r and force F, the load-stiffness term -[F]x [r]x, whose antisymmetric part sums
// to [M0]x / 2. symmetric_stiffness() removes it: the Hessian of the lines' potential.
#pragma once

#include <string>
#include <vector>

#include "engine/body/pose.hpp"
#include "engine/cases/case_spec.hpp"
#include "engine/floaters/floater_spec.hpp"
#include "engine/sim/floater_run.hpp"

namespace basintwin::sim {

struct OffsetSweepOptions {
  // Offsets of the translational DoFs [m] and the rotational DoFs [deg]; each finite, the
  // translations within +-1 m and the rotations within +-30 deg.
  std::vector<double> offsets_m = {-0.05, -0.025, -0.01, 0.0, 0.01, 0.025, 0.05};
  std::vector<double> offsets_deg = {-4.0, -2.0, -1.0, 0.0, 1.0, 2.0, 4.0};
  // Central-difference steps of the stiffness matrix [m], [rad]; > 0.
  double fd_step_m = 1e-4;
  double fd_step_rad = 1e-4;
  // Throws std::invalid_argument naming the field, its value and the constraint.
  void validate() const;
};

struct StaticOffset {
  int dof = 0;                                        // 0 surge .. 5 yaw
  double offset = 0.0;                                // [m] or [deg]
  body::Vector6d load = body::Vector6d::Zero();       // lines' load on the body [N, N m]
  body::Vector6d restoring = body::Vector6d::Zero();  // load - datum load
  std::vector<double> tensions;                       // fairlead tension per line [N]
};

struct MooringStiffness {
  body::Pose datum;  // static equilibrium of body and lines (or the design pose)
  body::Vector6d datum_load = body::Vector6d::Zero();
  std::vector<std::string> lines;   // line names, in tension order
  std::vector<double> pretensions;  // at the datum [N]
  std::vector<StaticOffset> sweep;  // DoF-major, offsets in the given order
  // K [N/m, N/rad; N m/m, N m/rad] about P, basin axes: rows Fx..Mz, columns surge..yaw.
  body::Matrix6d stiffness = body::Matrix6d::Zero();
};

// K minus [M0]x / 2 in the rotational block (see above): symmetric to the differencing error.
body::Matrix6d symmetric_stiffness(const MooringStiffness& k);

// The offset test of the case's floater (which must have lines). Throws
// std::invalid_argument for bad options or a floater without lines, std::runtime_error when
// the equilibrium or a line's static solve fails (naming the DoF and offset).
MooringStiffness mooring_stiffness(const cases::CaseSpec& spec,
                                   const floaters::FloaterSpec& floater,
                                   const OffsetSweepOptions& options = {},
                                   const CoupledOptions& coupled = {});

}  // namespace basintwin::sim
