// Driven runs of a case with its floater (issue 10, docs/drivers.md): the body follows a
// prescribed motion (`prescribed`), is held still (`fixed`), or only its mooring lines are
// simulated with their fairleads following a prescribed motion (`mooring_only`). Nothing is
// integrated for the body; the loads on it are what comes out.
//
// At every output time t the body's pose, twist and accelerations come from the motion
// (prescribed_motion.hpp); the wave kinematics are sampled at the strips of the prescribed
// pose every CoupledOptions::kinematics_interval (rounded to whole output intervals) and
// interpolated in time by a cubic, as in the coupled run; the Morison model gives its
// parts, and the lines are advanced implicitly (Mooring::step) on sub-steps of at most
// CoupledOptions::time_step with their fairleads at the prescribed poses. Before the run the
// lines are solved statically at the pose of t = 0.
//
// Channels (docs/conventions.md names; loads about the motion reference point, basin axes):
//   eta.<gauge>, paddle.stroke (as in every run);
//   surge, sway, heave [m], roll, pitch, yaw [deg]: the imposed motion relative to the datum;
//   prescribed and fixed only: force.Fx .. force.Mz [N, N m], the total hydrodynamic load,
//     and its parts force.<c>.hydrostatic (buoyancy of the volume below the instantaneous
//     surface), force.<c>.inertia (Froude-Krylov and diffraction inertia on the fluid
//     acceleration), force.<c>.added_mass (-A a, the added-mass reaction to the body's
//     acceleration, A the floater's constant added-mass matrix), force.<c>.drag (quadratic
//     drag on the relative velocity); the total is their sum. (A free run's force.* has no
//     added-mass part: there the reaction is part of the body's inertia, floater_run.hpp.)
//   with lines: tension.<line> [N] at the fairleads and mooring.Fx .. mooring.Mz [N, N m],
//     the lines' total load on the body;
//   mooring_only with node_positions: node.<line>.<i>.x|y|z [m], nodes anchor (0) to rope end.
#pragma once

#include <optional>

#include "engine/body/pose.hpp"
#include "engine/cases/case_spec.hpp"
#include "engine/floaters/floater_spec.hpp"
#include "engine/hydro/morison.hpp"
#include "engine/mooring/mooring.hpp"
#include "engine/sim/floater_run.hpp"
#include "engine/sim/wave_run.hpp"

namespace basintwin::sim {

struct DriverRunInfo {
  body::Pose datum;                 // the pose the motion is measured from
  body::Matrix6d added_mass;        // about the reference point, body axes [kg, kg m, kg m^2]
  std::vector<double> pretensions;  // fairlead tensions at the pose of t = 0 [N]
  int substeps = 1;                 // line steps per output interval
  RunTimings timings;
};

// The datum of a driven case: the static equilibrium of body and lines (solve_equilibrium
// from the design pose) or the design pose itself (the floater's origin at the basin's
// floater position, level), as spec.driver.datum says. Throws std::runtime_error when the
// equilibrium does not converge.
body::Pose driver_datum(const cases::CaseSpec& spec, const hydro::MorisonModel& model,
                        const floaters::FloaterSpec& floater, mooring::Mooring* lines,
                        const CoupledOptions& options = {});

// Runs a case whose driver is prescribed, fixed or mooring_only (spec.driver.mode != kFree).
// Throws std::invalid_argument for a free case, a bad floater or a mooring_only case whose
// floater has no lines; std::runtime_error when the equilibrium or a line step fails;
// RunCancelled on request. options.drag switches the Morison drag; time_step bounds the
// line sub-step; the other fields are those of the coupled run.
RunOutput run_driven(const cases::CaseSpec& spec, const floaters::FloaterSpec& floater,
                     const RunControl& control = {}, const CoupledOptions& options = {},
                     DriverRunInfo* info = nullptr);

}  // namespace basintwin::sim
