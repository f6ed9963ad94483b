// A lumped-mass mooring line (MoorDyn-style, Hall & Goupee 2015) with an optional linear
// spring in series at the fairlead, integrated implicitly so that the stiff rope does not
// dictate the body's time step (docs/mooring.md).
//
// Discretisation: N segments of unstretched length l0 = L / N between nodes 0..N. Node 0 is
// the anchor (fixed). Without a series spring node N is the fairlead and follows the body.
// With a series spring (k_s > 0) node N is the free rope end, tied to the body's fairlead
// point by a massless spring; then every node 1..N is dynamic.
//
// Data kinds are kept apart (OpenFAST habit): LineParams (fixed), LineState (continuous
// state), LineInputs (what the body gives), LineOutputs (what the body gets back).
#pragma once

#include <Eigen/Core>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/mooring/environment.hpp"

namespace basintwin::mooring {

// Seabed contact: a vertical spring-damper on every node below the bed, acting on the
// contact area d l of the node (MoorDyn's kBot/cBot). No friction. In a step the damping
// acts on the nodes that were below the bed at the start of the step (docs/mooring.md).
struct SeabedParams {
  // Water depth h [m]; the bed is the plane z = -h. Infinity = no seabed.
  double depth = std::numeric_limits<double>::infinity();
  // Bed stiffness k_b [Pa/m]: vertical force per contact area d l and per metre of
  // penetration. MoorDyn's default 3e6.
  double stiffness = 3.0e6;
  // Bed damping c_b [Pa s/m]: vertical force per contact area and per m/s of downward
  // velocity, while in contact. MoorDyn's default 3e5.
  double damping = 3.0e5;
};

struct LineParams {
  // Anchor position r_0 in the basin frame [m] (fixed for the whole run).
  Eigen::Vector3d anchor = Eigen::Vector3d::Zero();
  // Unstretched length of the rope L [m] (the series spring not included).
  double length = 1.0;
  // Volume-equivalent diameter d [m]: sets buoyancy, drag area and added mass.
  double diameter = 0.002;
  // Mass per unit unstretched length in air w [kg/m].
  double mass_per_length = 0.00625;
  // Axial stiffness EA [N]; the rope carries no compression.
  double axial_stiffness = 3.0e5;
  // Internal (axial) damping, given in one of two ways (at most one non-zero):
  //  - internal_damping: BA [N s], segment damping force BA * (dl/dt) / l0;
  //  - internal_damping_ratio: zeta [-], fraction of the critical damping of one segment
  //    (mass w l0 on stiffness EA / l0), i.e. BA = zeta * 2 l0 sqrt(EA w) (MoorDyn's
  //    negative-BA convention).
  // The segment carries T = max(0, EA strain + BA (dl/dt) / l0): damping acts wherever the
  // total is a tension, and neither part can push (docs/mooring.md, "The slack law").
  double internal_damping = 0.0;
  double internal_damping_ratio = 0.0;
  // Morison coefficients on the relative velocity (flow minus node), normal and tangential
  // to the line: drag on the areas d l (normal) and pi d l (tangential), added mass on the
  // displaced volume (pi d^2 / 4) l.
  double drag_normal = 1.2;            // Cdn [-]
  double drag_tangential = 0.008;      // Cdt [-]
  double added_mass_normal = 1.0;      // Can [-]
  double added_mass_tangential = 0.0;  // Cat [-]
  SeabedParams seabed;
  // Series spring at the fairlead: stiffness k_s [N/m], 0 = no spring (the rope ends at
  // the fairlead). Tension k_s (l_s - L_s) while stretched, no compression.
  double spring_stiffness = 0.0;
  // Unstretched length of the series spring L_s [m].
  double spring_length = 0.0;
  // Number of segments N [-], 1 to 1000.
  int segments = 20;
};

// Empty when params are valid, else a message naming the field, its value and what is
// allowed (the first problem found).
std::optional<std::string> validation_error(const LineParams& params);

// Time integration of the node equations M a = F(r, v, t).
enum class LineIntegrator {
  // Backward Euler: first order, L-stable, numerical damping ratio about omega dt / 2.
  kBackwardEuler,
  // Second-order backward differentiation (BDF2): L-stable, damping ratio of order
  // (omega dt)^3; falls back to one backward Euler step at the start and when dt changes.
  kBdf2,
};

struct LineSolverOptions {
  // Scheme for Line::step. Both are unconditionally stable for the linearised line.
  LineIntegrator integrator = LineIntegrator::kBdf2;
  // Newton iterations per step at most; a step that has not converged by then is split
  // into 2, 4, ... 64 sub-steps, and if those fail too Line::step throws std::runtime_error
  // naming the time, the worst node and segment and its state.
  int max_newton_iterations = 20;
  // Newton stops when the largest node position update is below this [m].
  double newton_tolerance = 1e-10;
  // Static solve: pseudo-transient Newton iterations at most, per pass (a low-tension
  // stiff rope can need a few hundred; each costs microseconds).
  int max_static_iterations = 2000;
  // Static solve: converged when the largest node force residual is below this fraction
  // of the force scale (wet weight of the line plus the largest tension) [-].
  double static_tolerance = 1e-10;
};

// Empty when options are valid, else a message naming the field, value and constraint.
std::optional<std::string> validation_error(const LineSolverOptions& options);

// Continuous state: every node, anchor (0) to rope end (N), basin frame.
struct LineState {
  double time = 0.0;                        // t [s]
  std::vector<Eigen::Vector3d> positions;   // r_i [m], N + 1 nodes
  std::vector<Eigen::Vector3d> velocities;  // dr_i/dt [m/s], N + 1 nodes
  // History for BDF2 (the state one step back); empty before the first step.
  std::vector<Eigen::Vector3d> previous_positions;
  std::vector<Eigen::Vector3d> previous_velocities;
  double previous_step = 0.0;  // the step that led to this state [s]; 0 = no history
};

// What the body gives the line: its fairlead point, basin frame.
struct LineInputs {
  Eigen::Vector3d fairlead_position = Eigen::Vector3d::Zero();  // [m]
  Eigen::Vector3d fairlead_velocity = Eigen::Vector3d::Zero();  // [m/s]
};

// What the line gives back.
struct LineOutputs {
  // Force of the line on the body at the fairlead [N], basin frame. With a spring: the
  // spring force. Without: the last segment's tension plus the fairlead node's weight in
  // water and fluid loads (the node's inertia, w l0 / 2 of mass, is neglected).
  Eigen::Vector3d fairlead_force = Eigen::Vector3d::Zero();
  // Fairlead tension |fairlead_force| [N] (what the basin's load cells measure).
  double fairlead_tension = 0.0;
  // Axial tension in the segment next to the anchor [N].
  double anchor_tension = 0.0;
  // Node positions r_0..r_N [m].
  std::vector<Eigen::Vector3d> node_positions;
};

// Outcome of a static equilibrium solve (a value, not an exception).
struct StaticSummary {
  bool converged = false;
  int iterations = 0;
  double residual = 0.0;  // largest node force residual at the end [N]
  std::string message;
  // The line's length is far too long or far too short for the span to the fairlead
  // (span_error): nothing was solved, the state is unchanged, and message names `length`.
  bool refused = false;
};

// Why a line of these params cannot be solved statically with its fairlead at
// `fairlead_position` [m], or empty. Refused (docs/mooring.md, "Static equilibrium"):
//  - far too short: the anchor-to-fairlead span D exceeds twice the unstretched reach
//    L + L_s (the line would have to double its length);
//  - far too long: with a seabed, L + L_s reaches at least the L-shaped path down to the
//    bed, along it and up to the fairlead (h_a + horizontal span + h_f, h the heights above
//    the bed): no shape with the line lifted off the bed exists, it would lie in a heap on
//    the frictionless bed, which has no unique static shape.
// The message starts with "length = L m" and gives the span.
std::optional<std::string> span_error(const LineParams& params,
                                      const Eigen::Vector3d& fairlead_position);

class Line {
 public:
  // Throws std::invalid_argument when params, options or the environment are invalid.
  // The line starts straight from the anchor to anchor + (L + L_s) along +x, at rest;
  // call solve_static before a run.
  explicit Line(LineParams params, Environment environment = {}, LineSolverOptions options = {});
  Line(const Line& other);
  Line& operator=(const Line& other);
  Line(Line&&) noexcept;
  Line& operator=(Line&&) noexcept;
  ~Line();

  // Static equilibrium (still water, no drag) for the given fairlead position: sets the
  // state to it (velocities zero, time unchanged, history cleared). A line refused by
  // span_error is not solved (summary.refused, state unchanged).
  StaticSummary solve_static(const Eigen::Vector3d& fairlead_position);

  // Advances the state by dt [s] to time t + dt, with the fairlead at `inputs` at the END of
  // the step (implicit coupling). Returns the outputs at t + dt. Throws std::invalid_argument
  // for dt <= 0 or non-finite inputs, std::runtime_error if Newton does not converge.
  LineOutputs step(const LineInputs& inputs, double dt);

  // Outputs of the current node state for a fairlead at `inputs`, without advancing the
  // state: the force a body solver sees at its intermediate (Runge-Kutta) stages. With a
  // spring this carries the spring's full stiffness to the body instantly. Uses the line's
  // work arrays: do not call it on the same Line from two threads at once.
  LineOutputs outputs(const LineInputs& inputs) const;
  // outputs(inputs).fairlead_force alone (no copy of the nodes): the same work arrays.
  Eigen::Vector3d fairlead_force(const LineInputs& inputs) const;

  // Mechanical energy [J]: kinetic (with added mass), elastic (rope, spring, seabed) and
  // potential of the weight in water, for a fairlead held at `fairlead_position`. Conserved
  // in a run without damping and drag, a fixed fairlead and Ca = 0.
  double mechanical_energy(const Eigen::Vector3d& fairlead_position) const;

  // Axial tension of every segment, anchor to rope end [N].
  std::vector<double> segment_tensions() const;
  // Axial tension of segment j (nodes j and j + 1) [N].
  double segment_tension(int j) const;

  // Newton iterations taken by the last step, over all its sub-steps (for benchmarks and
  // tuning), and the number of sub-steps it needed (1 unless Newton failed on the whole).
  int last_newton_iterations() const { return last_newton_iterations_; }
  int last_substeps() const { return last_substeps_; }

  const LineParams& params() const { return params_; }
  const Environment& environment() const { return environment_; }
  const LineState& state() const { return state_; }
  // Replaces the state (sizes must match N + 1; throws std::invalid_argument otherwise).
  void set_state(LineState state);

  bool has_spring() const { return params_.spring_stiffness > 0.0; }
  // Segment damping coefficient BA [N s] after resolving internal_damping_ratio.
  double damping_ba() const { return ba_; }
  // Weight in water per unit length (w - rho A) g [N/m]; negative for a buoyant line.
  double wet_weight_per_length() const;

 private:
  struct Blocks;
  struct Scratch;
  // Net force on every node except inertia; fills Jacobian blocks when jac != nullptr.
  void assemble(const std::vector<Eigen::Vector3d>& r, const std::vector<Eigen::Vector3d>& v,
                const Eigen::Vector3d& fair_r, const Eigen::Vector3d& fair_v, double t,
                bool dynamic, std::vector<Eigen::Vector3d>& force, Blocks* jac,
                bool allow_compression = false) const;
  void node_mass(const std::vector<Eigen::Vector3d>& r, int i, Eigen::Matrix3d& m) const;
  // Whether segment j carries tension, s = EA strain + BA (dl/dt) / l0 > 0 (the dynamic law).
  bool carries_tension(const std::vector<Eigen::Vector3d>& r, const std::vector<Eigen::Vector3d>& v,
                       int j) const;
  Eigen::Vector3d tangent(const std::vector<Eigen::Vector3d>& r, int i) const;
  // Line search of the implicit step (docs/mooring.md, "The solver"): the incremental
  // energy Pi whose gradient is the step's residual G, with the damping reference lengths,
  // tangents and flow frozen at the base iterate by freeze_energy_terms; line_search returns
  // the fraction of the Newton step in the scratch arrays to take.
  void freeze_energy_terms(const std::vector<Eigen::Vector3d>& r,
                           const std::vector<Eigen::Vector3d>& v, double t, double beta) const;
  double incremental_energy(const std::vector<Eigen::Vector3d>& r,
                            const std::vector<Eigen::Vector3d>& v, const Eigen::Vector3d& fair_r,
                            double beta) const;
  double line_search(const LineInputs& inputs, double t, double beta) const;
  // One implicit step of dt to `inputs`; false (state untouched) if Newton did not converge.
  bool advance(const LineInputs& inputs, double dt);
  int first_free() const { return 1; }
  int last_free() const { return has_spring() ? params_.segments : params_.segments - 1; }

  LineParams params_;
  Environment environment_;
  LineSolverOptions options_;
  LineState state_;
  double l0_ = 0.0;    // unstretched segment length [m]
  double area_ = 0.0;  // pi d^2 / 4 [m^2]
  double ba_ = 0.0;    // resolved internal damping [N s]
  int last_newton_iterations_ = 0;
  int last_substeps_ = 1;
  LineInputs last_inputs_;  // fairlead at the current state's time (sub-step interpolation)
  std::unique_ptr<Scratch> scratch_;  // work arrays of step() and outputs()
};

}  // namespace basintwin::mooring
