#include "engine/sim/driver_run.hpp"

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "engine/sim/kinematics_history.hpp"
#include "engine/sim/prescribed_motion.hpp"
#include "engine/waves/interrupt.hpp"

namespace basintwin::sim {

using body::Pose;
using body::Vector6d;
using body::Wrench;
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

mooring::BodyPose mooring_pose(const Pose& p) { return {p.position, p.rotation()}; }
mooring::BodyVelocity mooring_velocity(const body::Twist& t) { return {t.linear, t.angular}; }

// One load channel group: force.Fx .. force.Mz (or with a part suffix).
struct LoadChannels {
  std::string prefix, suffix;
  std::vector<std::vector<double>> columns = std::vector<std::vector<double>>(6);
  void push(const Vector6d& v) {
    for (int i = 0; i < 6; ++i) columns[i].push_back(v[i]);
  }
  void move_into(RunOutput& out) {
    const char* names[6] = {"Fx", "Fy", "Fz", "Mx", "My", "Mz"};
    for (int i = 0; i < 6; ++i) {
      out.add(prefix + names[i] + suffix, std::move(columns[i]));
    }
  }
};

}  // namespace

Pose driver_datum(const cases::CaseSpec& spec, const hydro::MorisonModel& model,
                  const floaters::FloaterSpec& floater, mooring::Mooring* lines,
                  const CoupledOptions& options) {
  Pose design;
  design.position = Vector3d(spec.basin.floater_x, spec.basin.floater_y, 0.0);
  if (spec.driver.datum == cases::MotionDatum::kDesign) return design;
  if (lines != nullptr) {
    const auto s = lines->solve_static(mooring_pose(design));
    if (!s.converged) throw std::runtime_error("floater " + floater.id + ": " + s.message);
  }
  const Equilibrium eq = solve_equilibrium(model, floater.body, lines, design, options);
  if (!eq.converged) throw std::runtime_error("floater " + floater.id + ": " + eq.message);
  return eq.pose;
}

RunOutput run_driven(const cases::CaseSpec& spec, const floaters::FloaterSpec& floater,
                     const RunControl& control, const CoupledOptions& options,
                     DriverRunInfo* info_out) {
  using cases::DriverMode;
  const DriverMode mode = spec.driver.mode;
  if (mode == DriverMode::kFree) {
    throw std::invalid_argument(
        "run_driven: driver.mode = \"free\" is a coupled run (run_floater)");
  }
  options.validate();
  if (auto errors = floaters::validation_errors(floater); !errors.empty()) {
    throw std::invalid_argument("floater " + floater.id + ": " + errors.front().message());
  }
  const bool hydro_loads = mode != DriverMode::kMooringOnly;
  if (!hydro_loads && floater.lines.empty()) {
    throw std::invalid_argument("driver.mode = \"mooring_only\" is not allowed: floater " +
                                floater.id + " has no mooring lines");
  }
  DriverRunInfo info;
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
  if ((options.mooring || !hydro_loads) && !floater.lines.empty()) {
    lines = std::make_unique<mooring::Mooring>(make_mooring(floater, spec.basin, rho, g));
  }
  const Pose datum = driver_datum(spec, model, floater, lines.get(), options);
  info.datum = datum;
  const Vector3d ref = floater.body.reference_point;
  info.added_mass = model.added_mass_matrix(datum, ref);

  // The motion: a fixed body holds the datum displaced by the case's initial offset.
  cases::MotionSpec motion_spec = spec.driver.motion;
  MotionState held;
  if (mode == DriverMode::kFixed) {
    motion_spec.type = cases::MotionType::kNone;
    const cases::InitialOffset& o = spec.initial_offset;
    held.q << o.surge, o.sway, o.heave, o.roll_deg * kDeg, o.pitch_deg * kDeg, o.yaw_deg * kDeg;
  }
  const PrescribedMotion motion(motion_spec);
  auto motion_state = [&](double t) { return mode == DriverMode::kFixed ? held : motion.at(t); };
  auto body_at = [&](double t) { return body_motion(motion_state(t), datum, ref); };

  std::unique_ptr<waves::WaveField> field;
  if (!wave_inputs.components.empty()) {
    field = std::make_unique<waves::WaveField>(wave_inputs.components, wave_inputs.basin,
                                               wave_inputs.options);
    if (hydro_loads) {
      const auto anchors = model.sample_points(datum);
      field->prepare_points(anchors);
    }
  }
  const BodyMotion start = body_at(0.0);
  if (lines) {
    const auto s = lines->solve_static(mooring_pose(start.pose));
    if (!s.converged) {
      throw std::runtime_error("floater " + floater.id + " at the pose of t = 0: " + s.message);
    }
    info.pretensions = lines->loads(mooring_pose(start.pose), {}).tensions;
  }
  info.timings.setup = seconds_since(t_setup);

  const double dt_out = 1.0 / spec.output_rate_hz;
  const int substeps = std::max(1, static_cast<int>(std::ceil(dt_out / options.time_step - 1e-9)));
  const double dt = dt_out / substeps;
  info.substeps = substeps;
  const auto n_out =
      static_cast<std::size_t>(std::llround(spec.duration * spec.output_rate_hz)) + 1;

  std::vector<std::vector<double>> motion_columns(6);
  LoadChannels total{"force.", ""}, hydrostatic{"force.", ".hydrostatic"},
      inertia{"force.", ".inertia"}, added{"force.", ".added_mass"}, drag{"force.", ".drag"},
      moor{"mooring.", ""};
  std::vector<std::vector<double>> tension(lines ? lines->size() : 0);
  std::vector<std::vector<std::vector<double>>> nodes;  // [line][node * 3 + axis][sample]
  const bool record_nodes = mode == DriverMode::kMooringOnly && spec.driver.node_positions && lines;
  if (record_nodes) {
    for (std::size_t i = 0; i < lines->size(); ++i) {
      nodes.emplace_back(3 * lines->line(i).state().positions.size());
    }
  }

  const hydro::LoadSelection selection{true, true, options.drag};
  const waves::WaveKinematics* kin = field.get();
  // The kinematics at the strips on a grid of kinematics_interval (a whole number of output
  // intervals), at the prescribed pose of each grid time, interpolated by a cubic in time as
  // in the coupled run (floater_run.hpp): the pose is known exactly, so only the cubic's
  // error, ~(omega interval)^4 / 40, remains.
  const double interval =
      dt_out * std::max(1, static_cast<int>(std::lround(options.kinematics_interval / dt_out)));
  detail::KinematicsHistory history(model, kin, interval, info.timings);
  const detail::KinematicsHistory::Predictor exact_pose = [&](double t_grid) {
    return body_at(t_grid).pose;
  };
  if (kin != nullptr && hydro_loads) history.start(0.0, exact_pose);
  mooring::MooringLoads line_loads;
  if (lines) line_loads = lines->loads(mooring_pose(start.pose), mooring_velocity(start.twist));

  const std::size_t report_every = std::max<std::size_t>(1, n_out / 100);
  for (std::size_t k = 0; k < n_out; ++k) {
    const double t = static_cast<double>(k) * dt_out;
    if (k > 0 && lines) {
      const auto t1 = Clock::now();
      const double t_prev = static_cast<double>(k - 1) * dt_out;
      for (int sub = 1; sub <= substeps; ++sub) {
        const double ts = sub == substeps ? t : t_prev + sub * dt;
        const BodyMotion bm = body_at(ts);
        try {
          line_loads = lines->step(mooring_pose(bm.pose), mooring_velocity(bm.twist), dt);
        } catch (const std::exception& e) {
          throw std::runtime_error("driven run: mooring failed at t = " + num(ts) +
                                   " s: " + e.what());
        }
      }
      info.timings.mooring += seconds_since(t1);
    }
    const MotionState ms = motion_state(t);
    const BodyMotion bm = body_motion(ms, datum, ref);
    for (int i = 0; i < 6; ++i) motion_columns[i].push_back(i < 3 ? ms.q[i] : ms.q[i] / kDeg);
    const Vector3d to_ref = bm.pose.attitude * ref;  // body origin -> reference point
    if (hydro_loads) {
      const hydro::FluidSamples& fluid = history.at(t, exact_pose);
      const auto t2 = Clock::now();
      const hydro::HydroLoads h = model.loads(bm.pose, bm.twist, fluid, selection);
      const Vector6d hs = h.hydrostatic.about_shifted(to_ref).vector();
      const Vector6d in = h.fluid_inertia.about_shifted(to_ref).vector();
      const Vector6d dr = h.drag.about_shifted(to_ref).vector();
      Vector6d acc;
      acc << bm.reference_acceleration, bm.angular_acceleration;
      const Vector6d am = -body::rotate_6x6(info.added_mass, bm.pose.rotation()) * acc;
      hydrostatic.push(hs);
      inertia.push(in);
      drag.push(dr);
      added.push(am);
      total.push(hs + in + dr + am);
      info.timings.hydro += seconds_since(t2);
    }
    if (lines) {
      const Wrench w = Wrench{line_loads.force, line_loads.moment}.about_shifted(to_ref);
      moor.push(w.vector());
      for (std::size_t i = 0; i < tension.size(); ++i) tension[i].push_back(line_loads.tensions[i]);
      if (record_nodes) {
        for (std::size_t i = 0; i < lines->size(); ++i) {
          const auto& pos = lines->line(i).state().positions;
          for (std::size_t j = 0; j < pos.size(); ++j) {
            for (int a = 0; a < 3; ++a) nodes[i][3 * j + a].push_back(pos[j][a]);
          }
        }
      }
    }
    // Every output sample: a step of a fine-rate run can take long, and the check is cheap.
    check_cancelled();
    if (k % report_every == 0) {
      if (control.progress) {
        control.progress(0.95 * static_cast<double>(k) / static_cast<double>(n_out - 1));
      }
    }
  }

  RunOutput out;
  out.engine_version = engine_version();
  out.dt = dt_out;
  const auto t_gauges = Clock::now();
  append_wave_channels(spec, field.get(), dt_out, n_out, out);
  info.timings.waves += seconds_since(t_gauges);
  const char* motion_names[6] = {"surge", "sway", "heave", "roll", "pitch", "yaw"};
  for (int i = 0; i < 6; ++i) {
    out.add(motion_names[i], std::move(motion_columns[i]));
  }
  if (lines) {
    const auto names = lines->tension_channels();
    for (std::size_t i = 0; i < names.size(); ++i) {
      out.add(names[i], std::move(tension[i]));
    }
  }
  if (hydro_loads) {
    total.move_into(out);
    hydrostatic.move_into(out);
    inertia.move_into(out);
    added.move_into(out);
    drag.move_into(out);
  }
  if (lines) moor.move_into(out);
  if (record_nodes) {
    const char axes[3] = {'x', 'y', 'z'};
    for (std::size_t i = 0; i < lines->size(); ++i) {
      const std::string line_name = lines->names()[i];
      for (std::size_t c = 0; c < nodes[i].size(); ++c) {
        out.add("node." + line_name + "." + std::to_string(c / 3) + "." + axes[c % 3],
                std::move(nodes[i][c]));
      }
    }
  }
  if (control.progress) control.progress(1.0);
  if (info_out != nullptr) *info_out = std::move(info);
  return out;
}

}  // namespace basintwin::sim
