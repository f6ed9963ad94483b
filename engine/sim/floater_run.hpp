// A case run with its floater (issue 4): the rigid body with Morison loads, nonlinear
// hydrostatics and the mooring lines, coupled in the time domain to the case's wave field.
//
// Scheme (docs/floater.md): the body is integrated by classical RK4 with a fixed step
// dt = (1 / output rate) / n, n the smallest integer with dt <= CoupledOptions::time_step, so
// outputs are exact samples of the integrated state (no interpolation). The wave kinematics
// are sampled at the strips on a coarser grid (kinematics_interval, at the pose predicted for
// each grid time) and interpolated in time by a cubic for every RK4 stage. The mooring lines
// are weakly coupled: the RK4 stages see their loads for the current line states and the
// stage's fairlead positions (Mooring::loads, which carries each series spring's stiffness
// instantly), and after the body step the lines are advanced implicitly (BDF2) to the body's
// end-of-step pose (Mooring::step). Lines are in still water (the wave drag on a 2 mm rope
// is negligible next to its spring force). Before the run the body and lines are brought to
// static equilibrium; a decay case then displaces the body (lines re-solved statically, as
// when the basin's operators hold the model) and releases it at t = 0.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "engine/body/rigid_body.hpp"
#include "engine/cases/case_spec.hpp"
#include "engine/floaters/floater_spec.hpp"
#include "engine/hydro/morison.hpp"
#include "engine/mooring/mooring.hpp"
#include "engine/sim/run.hpp"
#include "engine/sim/wave_run.hpp"

namespace basintwin::sim {

struct CoupledOptions {
  // Largest body step [s]; > 0. RK4 is stable for omega dt < 2.8; the stiffest rigid-body
  // mode of the built-ins (heave with the series springs) has omega < 5 rad/s, and the
  // wave forcing at 2 s is resolved to ~1e-5 by 400 steps per period: 5 ms is the default.
  double time_step = 0.005;
  // Wave kinematics are sampled at the strips every kinematics_interval [s] (rounded to a
  // whole number of body steps, at least one) and interpolated in time by a cubic through
  // four samples: 25 ms resolves the fourth harmonic of a 2 s wave to ~1e-4. > 0.
  double kinematics_interval = 0.025;
  // Include the mooring lines (false: a free-floating body; tests of hydrostatics).
  bool mooring = true;
  // Morison drag on the members and plates (false: potential-flow inertia only).
  bool drag = true;
  // Divergence: the run stops with an error once the reference point leaves the static
  // equilibrium by more than this [m] or the body tilts by more than divergence_angle_deg.
  double divergence_offset = 3.0;
  double divergence_angle_deg = 60.0;
  // Static equilibrium: Newton iterations at most, and the tolerance on the force residual as
  // a fraction of the body's weight [-].
  int equilibrium_iterations = 40;
  double equilibrium_tolerance = 1e-9;

  // Throws std::invalid_argument naming the field, its value and the constraint.
  void validate() const;
};

// Wall-clock time spent in each part of a run [s].
struct RunTimings {
  double setup = 0.0;     // wave field construction, static equilibrium
  double waves = 0.0;     // wave kinematics at the strips and the gauge series
  double hydro = 0.0;     // Morison loads
  double mooring = 0.0;   // line loads and line steps
  double body = 0.0;      // RK4 algebra and (M + A) solves (total minus the others)
  std::size_t steps = 0;  // body steps taken
};

// What the run found besides its channels.
struct FloaterRunInfo {
  body::Pose equilibrium;  // static equilibrium of body and lines (the motions' datum)
  bool equilibrium_converged = false;
  int equilibrium_iterations = 0;
  body::Matrix6d added_mass;        // about G, body axes [kg, kg m, kg m^2]
  std::vector<double> pretensions;  // fairlead tensions at equilibrium [N], per line
  double time_step = 0.0;           // body step used [s]
  RunTimings timings;
};

// Static equilibrium of a floater's body (weight and buoyancy) and its lines, from `start`.
struct Equilibrium {
  bool converged = false;
  int iterations = 0;
  body::Pose pose;
  double residual_force = 0.0;   // |F| at the end [N]
  double residual_moment = 0.0;  // |M| about the origin at the end [N m]
  std::string message;
};
Equilibrium solve_equilibrium(const hydro::MorisonModel& model, const body::BodyParams& body,
                              mooring::Mooring* lines, const body::Pose& start,
                              const CoupledOptions& options = {});

// The mooring of a floater placed in a case's basin (anchors from the floater's position and
// the basin's bed).
mooring::Mooring make_mooring(const floaters::FloaterSpec& floater, const cases::BasinSpec& basin,
                              double water_density = 1000.0, double gravity = 9.81);

// Runs the case with the floater. Channels: eta.<gauge> for every recorded gauge,
// paddle.stroke (unless ideal or still water), surge, sway, heave [m], roll, pitch, yaw [deg]
// at the reference point relative to the static equilibrium, tension.<line> [N] at the
// fairleads, force.Fx, force.Fy, force.Fz [N], force.Mx, force.My, force.Mz [N m]: the
// hydrodynamic load (buoyancy, Froude-Krylov and diffraction inertia, drag; not the
// added-mass reaction) about the reference point, basin axes. Throws std::invalid_argument
// for a bad case or floater, std::runtime_error naming the time and state when the run
// diverges (non-finite or runaway state) or the equilibrium fails, RunCancelled on request.
RunOutput run_floater(const cases::CaseSpec& spec, const floaters::FloaterSpec& floater,
                      const RunControl& control = {}, const CoupledOptions& options = {},
                      FloaterRunInfo* info = nullptr);

// The floater a case names (a built-in id, or its inline definition); empty when the case has
// none. Throws std::invalid_argument for an unknown id or an invalid inline definition.
std::optional<floaters::FloaterSpec> case_floater(const cases::CaseSpec& spec);

}  // namespace basintwin::sim
