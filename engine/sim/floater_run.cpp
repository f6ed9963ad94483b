#include "engine/sim/floater_run.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "engine/floaters/catalog.hpp"
#include "engine/floaters/floater_parser.hpp"
#include "engine/sim/driver_run.hpp"
#include "engine/sim/kinematics_history.hpp"
#include "engine/waves/interrupt.hpp"

namespace basintwin::sim {

using body::Matrix6d;
using body::Pose;
using body::Twist;
using body::Vector6d;
using body::Wrench;
using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

Quaterniond rotation_vector(const Vector3d& r) {
  const double angle = r.norm();
  if (angle < 1e-300) return Quaterniond::Identity();
  return Quaterniond(Eigen::AngleAxisd(angle, r / angle));
}

Pose perturbed(const Pose& p, const Vector6d& d) {
  Pose out;
  out.position = p.position + d.head<3>();
  out.attitude = (rotation_vector(d.tail<3>()) * p.attitude).normalized();
  return out;
}

mooring::BodyPose mooring_pose(const Pose& p) { return {p.position, p.rotation()}; }
mooring::BodyVelocity mooring_velocity(const Twist& t) { return {t.linear, t.angular}; }

// Weight, buoyancy and line loads about the origin for a body at `pose` in still water.
Vector6d static_residual(const hydro::MorisonModel& model, const body::BodyParams& body,
                         const mooring::Mooring* lines, const Pose& pose) {
  const hydro::HydroLoads h = model.loads(pose, {}, model.still_water(), {true, false, false});
  Wrench w = h.hydrostatic;
  const Vector3d weight(0.0, 0.0, -body.mass * model.params().gravity);
  w.force += weight;
  w.moment += (pose.attitude * body.cog).cross(weight);
  if (lines != nullptr && lines->size() > 0) {
    const mooring::MooringLoads m = lines->static_loads(mooring_pose(pose));
    w.force += m.force;
    w.moment += m.moment;
  }
  return w.vector();
}

}  // namespace

void CoupledOptions::validate() const {
  auto bad = [](const std::string& field, double v, const std::string& allowed) {
    throw std::invalid_argument("coupled." + field + " = " + num(v) +
                                " is not allowed: " + allowed);
  };
  if (!(time_step > 0.0) || time_step > 0.1) bad("time_step", time_step, "0 < time_step <= 0.1 s");
  if (!(kinematics_interval > 0.0) || kinematics_interval > 1.0) {
    bad("kinematics_interval", kinematics_interval, "0 < kinematics_interval <= 1 s");
  }
  if (!(divergence_offset > 0.0)) bad("divergence_offset", divergence_offset, "> 0 m");
  if (!(divergence_angle_deg > 0.0) || divergence_angle_deg > 180.0) {
    bad("divergence_angle_deg", divergence_angle_deg, "0 < angle <= 180 deg");
  }
  if (equilibrium_iterations < 1) bad("equilibrium_iterations", equilibrium_iterations, ">= 1");
  if (!(equilibrium_tolerance > 0.0)) bad("equilibrium_tolerance", equilibrium_tolerance, "> 0");
}

Equilibrium solve_equilibrium(const hydro::MorisonModel& model, const body::BodyParams& body,
                              mooring::Mooring* lines, const Pose& start,
                              const CoupledOptions& options) {
  Equilibrium eq;
  eq.pose = start;
  const double weight = body.mass * model.params().gravity;
  const double length_scale = std::max(1e-3, body.reference_point.norm() + body.cog.norm() + 0.1);
  auto converged = [&](const Vector6d& r) {
    return r.head<3>().norm() <= options.equilibrium_tolerance * weight &&
           r.tail<3>().norm() <= options.equilibrium_tolerance * weight * length_scale;
  };
  Vector6d r = static_residual(model, body, lines, eq.pose);
  for (eq.iterations = 0; eq.iterations < options.equilibrium_iterations; ++eq.iterations) {
    if (converged(r)) break;
    // Jacobian by central differences (1e-6 m, 1e-6 rad).
    Matrix6d jac;
    const double h = 1e-6;
    for (int j = 0; j < 6; ++j) {
      Vector6d d = Vector6d::Zero();
      d[j] = h;
      jac.col(j) = (static_residual(model, body, lines, perturbed(eq.pose, d)) -
                    static_residual(model, body, lines, perturbed(eq.pose, -d))) /
                   (2.0 * h);
    }
    // Free DoFs (no stiffness: surge, sway, yaw without lines) get no update: the SVD
    // pseudo-inverse drops directions with a vanishing singular value.
    Eigen::JacobiSVD<Matrix6d> svd(jac, Eigen::ComputeFullU | Eigen::ComputeFullV);
    svd.setThreshold(1e-9);
    Vector6d step = -svd.solve(r);
    // Damped Newton: halve the step until the residual decreases (the lines are stiff and
    // go slack when pushed too far).
    double scale = 1.0;
    const double limit = 0.2;  // at most 0.2 m or 0.2 rad per iteration
    if (step.cwiseAbs().maxCoeff() > limit) scale = limit / step.cwiseAbs().maxCoeff();
    Vector6d r_new;
    Pose trial;
    for (int k = 0; k < 30; ++k) {
      trial = perturbed(eq.pose, scale * step);
      r_new = static_residual(model, body, lines, trial);
      if (r_new.norm() < r.norm() || k == 29) break;
      scale *= 0.5;
    }
    eq.pose = trial;
    r = r_new;
  }
  eq.converged = converged(r);
  eq.residual_force = r.head<3>().norm();
  eq.residual_moment = r.tail<3>().norm();
  if (!eq.converged) {
    eq.message = "static equilibrium of body and lines did not converge in " +
                 std::to_string(eq.iterations) + " iterations: residual force " +
                 num(eq.residual_force) + " N, moment " + num(eq.residual_moment) + " N m";
  }
  return eq;
}

mooring::Mooring make_mooring(const floaters::FloaterSpec& floater, const cases::BasinSpec& basin,
                              double water_density, double gravity) {
  std::vector<mooring::AttachedLine> lines;
  for (const auto& l : floater.lines) {
    mooring::AttachedLine a;
    a.name = l.name;
    a.line = l.line;
    const double z = l.anchor_z.value_or(-basin.depth);
    if (z < -basin.depth - 1e-9 || z > 0.0) {
      throw std::invalid_argument("floater " + floater.id + ": line " + l.name + " anchor z = " +
                                  num(z) + " m is outside the water column of basin " + basin.id +
                                  " (depth " + num(basin.depth) + " m)");
    }
    a.line.anchor =
        Vector3d(basin.floater_x + l.anchor_offset.x(), basin.floater_y + l.anchor_offset.y(), z);
    if (a.line.anchor.x() < 0.0 || a.line.anchor.x() > basin.length || a.line.anchor.y() < 0.0 ||
        a.line.anchor.y() > basin.width) {
      throw std::invalid_argument("floater " + floater.id + ": line " + l.name + " anchor (" +
                                  num(a.line.anchor.x()) + ", " + num(a.line.anchor.y()) +
                                  ") m is outside basin " + basin.id + " (" + num(basin.length) +
                                  " m x " + num(basin.width) + " m) with the floater at (" +
                                  num(basin.floater_x) + ", " + num(basin.floater_y) + ")");
    }
    a.line.seabed.depth = basin.depth;
    a.fairlead = l.fairlead;
    lines.push_back(std::move(a));
  }
  mooring::Environment env;
  env.water_density = water_density;
  env.gravity = gravity;
  return mooring::Mooring(std::move(lines), env);
}

std::optional<floaters::FloaterSpec> case_floater(const cases::CaseSpec& spec) {
  if (!spec.floater) return std::nullopt;
  if (!spec.floater_definition.empty()) {
    const auto parsed = floaters::parse_floater(nlohmann::json::parse(spec.floater_definition));
    if (!parsed.ok()) throw std::invalid_argument(parsed.message());
    return *parsed.value;
  }
  const floaters::FloaterSpec* f = floaters::find_builtin_floater(*spec.floater);
  if (f == nullptr) {
    throw std::invalid_argument("floater = \"" + *spec.floater +
                                "\" is not allowed: must be a built-in floater id (" +
                                floaters::builtin_floater_ids() + ") or an inline definition");
  }
  return *f;
}

RunOutput run_floater(const cases::CaseSpec& spec, const floaters::FloaterSpec& floater,
                      const RunControl& control, const CoupledOptions& options,
                      FloaterRunInfo* info_out) {
  options.validate();
  if (auto errors = floaters::validation_errors(floater); !errors.empty()) {
    throw std::invalid_argument("floater " + floater.id + ": " + errors.front().message());
  }
  FloaterRunInfo info;
  const auto t_setup = Clock::now();
  const auto check_cancelled = [&] {
    if (control.cancelled && control.cancelled()) throw RunCancelled();
  };
  check_cancelled();
  // Cancellation reaches the wave field's setup (pair table, free waves, anchors) and series.
  const waves::InterruptScope interrupt(interrupt_hook(control));

  const WaveModelInputs wave_inputs = wave_model_inputs(spec);
  const double rho = wave_inputs.options.water_density;
  const double g = wave_inputs.options.gravity;

  hydro::MorisonParams hp;
  hp.members = floater.members;
  hp.plates = floater.plates;
  hp.water_density = rho;
  hp.gravity = g;
  const hydro::MorisonModel model(hp);

  std::unique_ptr<mooring::Mooring> lines;
  if (options.mooring && !floater.lines.empty()) {
    lines = std::make_unique<mooring::Mooring>(make_mooring(floater, spec.basin, rho, g));
  }

  // Static equilibrium from the design pose (origin at the basin's floater position).
  Pose design;
  design.position = Vector3d(spec.basin.floater_x, spec.basin.floater_y, 0.0);
  if (lines) {
    const auto s = lines->solve_static(mooring_pose(design));
    if (!s.converged) throw std::runtime_error("floater " + floater.id + ": " + s.message);
  }
  const Equilibrium eq = solve_equilibrium(model, floater.body, lines.get(), design, options);
  if (!eq.converged) throw std::runtime_error("floater " + floater.id + ": " + eq.message);
  info.equilibrium = eq.pose;
  info.equilibrium_converged = eq.converged;
  info.equilibrium_iterations = eq.iterations;

  body::BodyParams bp = floater.body;
  bp.added_mass = model.added_mass_matrix(eq.pose, bp.cog);
  info.added_mass = bp.added_mass;
  const body::RigidBody rigid(bp, g);

  // Initial pose: the equilibrium displaced about the reference point (decay tests).
  const cases::InitialOffset& off = spec.initial_offset;
  Pose start = eq.pose;
  {
    const Quaterniond rot = Quaterniond(Eigen::AngleAxisd(off.yaw_deg * kDeg, Vector3d::UnitZ()) *
                                        Eigen::AngleAxisd(off.pitch_deg * kDeg, Vector3d::UnitY()) *
                                        Eigen::AngleAxisd(off.roll_deg * kDeg, Vector3d::UnitX()));
    const Vector3d ref = eq.pose.to_basin(bp.reference_point);
    start.attitude = (rot * eq.pose.attitude).normalized();
    start.position =
        ref + Vector3d(off.surge, off.sway, off.heave) - start.attitude * bp.reference_point;
  }
  if (lines) {
    const auto s = lines->solve_static(mooring_pose(eq.pose));
    if (!s.converged) throw std::runtime_error("floater " + floater.id + ": " + s.message);
    for (const double t : lines->static_loads(mooring_pose(eq.pose)).tensions)
      info.pretensions.push_back(t);
    const auto s0 = lines->solve_static(mooring_pose(start));
    if (!s0.converged)
      throw std::runtime_error("floater " + floater.id + " at the initial offset: " + s0.message);
  }

  // Wave field, with the strips' mean positions as second-order anchors.
  std::unique_ptr<waves::WaveField> field;
  if (!wave_inputs.components.empty()) {
    field = std::make_unique<waves::WaveField>(wave_inputs.components, wave_inputs.basin,
                                               wave_inputs.options);
    const auto anchors = model.sample_points(eq.pose);
    field->prepare_points(anchors);
  }
  info.timings.setup = seconds_since(t_setup);

  // Step and output grid.
  const double dt_out = 1.0 / spec.output_rate_hz;
  const int substeps = std::max(1, static_cast<int>(std::ceil(dt_out / options.time_step - 1e-9)));
  const double dt = dt_out / substeps;
  info.time_step = dt;
  const auto n_out =
      static_cast<std::size_t>(std::llround(spec.duration * spec.output_rate_hz)) + 1;

  RunOutput out;
  out.engine_version = engine_version();
  out.dt = dt_out;
  std::vector<std::vector<double>> motion(6), force(6), tension(lines ? lines->size() : 0);
  for (auto& c : motion) c.reserve(n_out);
  for (auto& c : force) c.reserve(n_out);
  for (auto& c : tension) c.reserve(n_out);

  const waves::WaveKinematics* kin = field.get();
  body::BodyState state = rigid.state_from(start, {}, 0.0);
  const double interval =
      dt * std::max(1, static_cast<int>(std::lround(options.kinematics_interval / dt)));
  detail::KinematicsHistory history(model, kin, interval, info.timings);
  if (kin != nullptr) history.start(0.0, start);
  const hydro::LoadSelection selection{true, true, options.drag};
  // Pose predicted for a later time from the current state (constant velocities).
  auto predictor = [&](double t_target) {
    Pose p = rigid.pose(state);
    const Twist tw = rigid.twist(state);
    const double h = t_target - state.time;
    p.position += h * tw.linear;
    p.attitude = (rotation_vector(h * tw.angular) * p.attitude).normalized();
    return p;
  };

  std::vector<double> last_tensions;
  if (lines) last_tensions = lines->loads(mooring_pose(start), {}).tensions;

  // The Morison loads of the last recorded state: the next body step's first stage is that
  // state in the same fluid, so it takes them from here (the same inputs, the same values).
  struct RecordedLoads {
    bool valid = false;
    body::BodyState state;
    double fluid_time = 0.0;
    Wrench total;  // about the origin
  } recorded;
  auto same_state = [](const body::BodyState& a, const body::BodyState& b) {
    return a.time == b.time && a.position == b.position &&
           a.attitude.coeffs() == b.attitude.coeffs() && a.velocity == b.velocity &&
           a.angular_velocity == b.angular_velocity;
  };
  auto record = [&](const body::BodyState& s) {
    const hydro::FluidSamples& fluid = history.at(s.time, predictor);
    const body::BodyOutputs o = rigid.outputs(s, eq.pose);
    const double m[6] = {o.surge, o.sway, o.heave, o.roll, o.pitch, o.yaw};
    for (int i = 0; i < 6; ++i) motion[i].push_back(m[i]);
    const auto t1 = Clock::now();
    const Pose p = rigid.pose(s);
    recorded.total = model.loads(p, rigid.twist(s), fluid, selection).total();
    recorded.state = s;
    recorded.fluid_time = fluid.time;
    recorded.valid = true;
    const Wrench w = recorded.total.about_shifted(p.attitude * bp.reference_point);
    info.timings.hydro += seconds_since(t1);
    const Vector6d v = w.vector();
    for (int i = 0; i < 6; ++i) force[i].push_back(v[i]);
    for (std::size_t i = 0; i < tension.size(); ++i) tension[i].push_back(last_tensions[i]);
  };
  auto diverged = [&](const body::BodyState& s) -> std::string {
    if (!s.finite()) return "non-finite state";
    const body::BodyOutputs o = rigid.outputs(s, eq.pose);
    const double offset = std::sqrt(o.surge * o.surge + o.sway * o.sway + o.heave * o.heave);
    const Eigen::AngleAxisd rel(s.attitude * eq.pose.attitude.inverse());
    const double angle = std::abs(rel.angle()) / kDeg;
    if (offset > options.divergence_offset) {
      return "offset " + num(offset) + " m exceeds " + num(options.divergence_offset) + " m";
    }
    if (angle > options.divergence_angle_deg) {
      return "tilt " + num(angle) + " deg exceeds " + num(options.divergence_angle_deg) + " deg";
    }
    return {};
  };
  auto describe = [&](const body::BodyState& s) {
    const body::BodyOutputs o = rigid.outputs(s, eq.pose);
    std::ostringstream m;
    m << "surge " << o.surge << " m, sway " << o.sway << " m, heave " << o.heave << " m, roll "
      << o.roll << " deg, pitch " << o.pitch << " deg, yaw " << o.yaw << " deg";
    return m.str();
  };

  record(state);
  const double waves_before_loop = info.timings.waves;
  const auto t_loop = Clock::now();
  const std::size_t report_every = std::max<std::size_t>(1, n_out / 100);
  for (std::size_t k = 1; k < n_out; ++k) {
    for (int sub = 0; sub < substeps; ++sub) {
      auto loads = [&](const body::BodyState& s) {
        const hydro::FluidSamples& fl = history.at(s.time, predictor);
        const Pose p = rigid.pose(s);
        const Twist v = rigid.twist(s);
        const auto t1 = Clock::now();
        Wrench w = recorded.valid && fl.time == recorded.fluid_time && same_state(s, recorded.state)
                       ? recorded.total
                       : model.loads(p, v, fl, selection).total();
        const auto t2 = Clock::now();
        info.timings.hydro += std::chrono::duration<double>(t2 - t1).count();
        if (lines) {
          const mooring::MooringLoads ml = lines->loads(mooring_pose(p), mooring_velocity(v));
          w.force += ml.force;
          w.moment += ml.moment;
          info.timings.mooring += seconds_since(t2);
        }
        // About the origin -> about G.
        return w.about_shifted(s.position - p.position);
      };
      body::BodyState next = rigid.step_rk4(state, dt, loads);
      if (const std::string why = diverged(next); !why.empty()) {
        throw std::runtime_error(
            "floater run diverged at t = " + num(next.time) + " s: " + why + " (" + describe(next) +
            "); last finite state at t = " + num(state.time) + " s: " + describe(state));
      }
      if (lines) {
        const auto t1 = Clock::now();
        try {
          last_tensions =
              lines->step(mooring_pose(rigid.pose(next)), mooring_velocity(rigid.twist(next)), dt)
                  .tensions;
        } catch (const std::exception& e) {
          throw std::runtime_error("floater run: mooring failed at t = " + num(next.time) + " s (" +
                                   describe(next) + "): " + e.what());
        }
        info.timings.mooring += seconds_since(t1);
      }
      state = next;
      ++info.timings.steps;
    }
    record(state);
    // Every output sample: a step of a fine-rate run can take long, and the check is cheap.
    check_cancelled();
    if (k % report_every == 0) {
      if (control.progress)
        control.progress(0.95 * static_cast<double>(k) / static_cast<double>(n_out - 1));
    }
  }
  const double loop = seconds_since(t_loop);
  // The loop's time not spent in waves, Morison loads or lines is the body's (RK4, solves);
  // the waves' time so far includes the two start-up samples taken before the loop.
  info.timings.body = std::max(0.0, loop - (info.timings.waves - waves_before_loop) -
                                        info.timings.hydro - info.timings.mooring);

  // Gauges and paddle, as in the wave-only run.
  const auto t_gauges = Clock::now();
  append_wave_channels(spec, field.get(), dt_out, n_out, out);
  info.timings.waves += seconds_since(t_gauges);
  const char* motion_names[6] = {"surge", "sway", "heave", "roll", "pitch", "yaw"};
  for (int i = 0; i < 6; ++i) {
    out.add(motion_names[i], std::move(motion[i]));
  }
  if (lines) {
    const auto names = lines->tension_channels();
    for (std::size_t i = 0; i < names.size(); ++i) {
      out.add(names[i], std::move(tension[i]));
    }
  }
  const char* force_names[6] = {"force.Fx", "force.Fy", "force.Fz",
                                "force.Mx", "force.My", "force.Mz"};
  for (int i = 0; i < 6; ++i) {
    out.add(force_names[i], std::move(force[i]));
  }
  if (control.progress) control.progress(1.0);
  if (info_out != nullptr) *info_out = std::move(info);
  return out;
}

}  // namespace basintwin::sim
