#include "engine/cfd/case_tank.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "engine/cases/derived.hpp"
#include "engine/sim/run.hpp"
#include "engine/sim/wave_run.hpp"
#include "engine/waves/dispersion.hpp"

namespace basintwin::cfd {

std::size_t tank_samples(const cases::CaseSpec& spec) {
  return static_cast<std::size_t>(std::llround(spec.duration * spec.output_rate_hz)) + 1;
}

std::string tank_engine_version() {
  return sim::engine_version() + "; tank " + std::to_string(kTankGeneratorRevision);
}

TankInput tank_input(const cases::CaseSpec& spec) {
  if (spec.solver.kind != cases::SolverKind::kOpenFoam) {
    throw std::invalid_argument("solver.kind = \"" + cases::to_string(spec.solver.kind) +
                                "\": the tank runs only solver \"openfoam\"");
  }
  TankInput in;
  const cases::BasinSpec& b = spec.basin;
  in.length = b.length;
  in.depth = b.depth;
  in.hinge_height = b.hinge_height;
  in.beach_length = b.beach_length;
  const cases::WaveSpec& w = spec.wave;
  double omega_p = 0.0;
  if (w.type == cases::WaveType::kFocused) {
    in.hs = w.hs;
    omega_p = 2.0 * std::numbers::pi / w.tp;
  } else if (w.type == cases::WaveType::kRegular) {
    in.hs = w.height;
    omega_p = 2.0 * std::numbers::pi / w.period;
  } else if (w.type == cases::WaveType::kComponents) {
    // Hs = 4 sqrt(m0), m0 = sum a^2 / 2; the peak is the largest component.
    double m0 = 0.0, largest = -1.0;
    for (const auto& k : w.components) {
      m0 += 0.5 * k.amplitude * k.amplitude;
      if (k.amplitude > largest) {
        largest = k.amplitude;
        omega_p = k.omega;
      }
    }
    in.hs = 4.0 * std::sqrt(m0);
  }
  if (!(in.hs > 0.0) || !(omega_p > 0.0)) {
    throw std::invalid_argument("wave: the tank needs a wave with a height and a period (type \"" +
                                cases::to_string(w.type) + "\")");
  }
  in.peak_period = 2.0 * std::numbers::pi / omega_p;
  in.peak_wavelength = 2.0 * std::numbers::pi / waves::wave_number(omega_p, b.depth);
  const auto mesh = parse_mesh_name(spec.solver.mesh);
  if (!mesh)
    throw std::invalid_argument("solver.mesh = \"" + spec.solver.mesh + "\" is not a mesh name");
  in.mesh = *mesh;
  for (const auto& name : spec.gauges) {
    const cases::Gauge* g = b.find_gauge(name);
    if (g == nullptr || !g->present) {
      throw std::invalid_argument("gauges: \"" + name + "\" has no position in basin " + b.id);
    }
    in.gauges.push_back({g->name, g->x});
  }
  in.duration = spec.duration;
  in.ranks = spec.solver.ranks;
  in.flap = spec.solver.flap == "emulated" ? FlapMotion::kEmulated : FlapMotion::kMoving;
  in.max_courant = spec.solver.max_courant;
  const auto field = sim::make_wave_field(spec);
  if (!field) throw std::invalid_argument("wave.type = \"still\": the tank needs a paddle signal");
  in.stroke_t0 = 0.0;
  in.stroke_dt = 1.0 / spec.output_rate_hz;
  in.stroke = field->paddle_stroke_series(0.0, in.stroke_dt, tank_samples(spec));
  // From rest: the signal's first peak period tapered in (tank.hpp, taper_start).
  taper_start(in.stroke, in.stroke_t0, in.stroke_dt, kStartTaperPeriods * in.peak_period);
  return in;
}

}  // namespace basintwin::cfd
