#include "engine/cfd/case_tank.hpp"

#include <cmath>
#include <complex>
#include <map>
#include <numbers>
#include <stdexcept>

#include "engine/cases/derived.hpp"
#include "engine/sim/run.hpp"
#include "engine/sim/wave_run.hpp"
#include "engine/waves/dispersion.hpp"
#include "engine/waves/wavemaker.hpp"

namespace basintwin::cfd {

std::vector<double> snake_stroke_series(const waves::WaveField& field, double y, double t0,
                                        double dt, std::size_t n) {
  std::vector<double> out(n, 0.0);
  if (field.options().generation == waves::Generation::kIdeal) return out;
  using Complex = std::complex<double>;
  const double df = field.frequency_step_hz();
  const waves::Basin& basin = field.basin();
  // Complex stroke per frequency bin j (frequency j df): Re sum B_j e^{-i 2 pi j df t}.
  std::map<long, Complex> bins;
  const auto bin = [&](double omega) { return std::lround(omega / (2.0 * std::numbers::pi * df)); };
  for (const auto& c : field.components()) {
    bins[bin(c.omega)] += waves::flap_stroke_per_amplitude(c.k, c.direction, basin) *
                          std::polar(c.amplitude, c.phase + c.k * std::sin(c.direction) * y);
  }
  if (field.options().generation == waves::Generation::kFlap2) {
    for (const auto& f : field.free_waves()) {
      bins[bin(f.omega)] += -waves::flap_stroke_per_amplitude(f.k, f.direction, basin) *
                            std::polar(f.amplitude, f.phase + f.k * std::sin(f.direction) * y);
    }
  }
  // A rotation per sample, re-anchored every 64 samples (round-off stays at 1e-15 of the sum).
  constexpr std::size_t kResync = 64;
  std::vector<Complex> c, r;
  std::vector<double> w;
  for (const auto& [j, b] : bins) {
    c.push_back(b);
    w.push_back(2.0 * std::numbers::pi * df * static_cast<double>(j));
    r.push_back(std::polar(1.0, -w.back() * dt));
  }
  std::vector<Complex> cur(c.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (i % kResync == 0) {
      const double t = t0 + static_cast<double>(i) * dt;
      for (std::size_t q = 0; q < c.size(); ++q) cur[q] = c[q] * std::polar(1.0, -w[q] * t);
    }
    double sum = 0.0;
    for (std::size_t q = 0; q < cur.size(); ++q) {
      sum += cur[q].real();
      cur[q] *= r[q];
    }
    out[i] = sum;
  }
  return out;
}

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
    in.gauges.push_back({g->name, g->x, g->y});
  }
  in.duration = spec.duration;
  in.ranks = spec.solver.ranks;
  in.flap = spec.solver.flap == "emulated" ? FlapMotion::kEmulated : FlapMotion::kMoving;
  in.max_courant = spec.solver.max_courant;
  const auto field = sim::make_wave_field(spec);
  if (!field) throw std::invalid_argument("wave.type = \"still\": the tank needs a paddle signal");
  in.stroke_t0 = 0.0;
  in.stroke_dt = 1.0 / spec.output_rate_hz;
  const std::size_t n = tank_samples(spec);
  const double taper = kStartTaperPeriods * in.peak_period;
  in.stroke = field->paddle_stroke_series(0.0, in.stroke_dt, n);
  // From rest: the signal's first peak period tapered in (tank.hpp, taper_start).
  taper_start(in.stroke, in.stroke_t0, in.stroke_dt, taper);
  in.dimensions = spec.solver.dimensions;
  if (in.dimensions == 3) {
    // The snake: one signal per point column of the flap (the segments' edges).
    in.width = b.width;
    in.aspect = spec.solver.aspect;
    const int ny = tank_y_cells(in);
    for (int j = 0; j <= ny; ++j) {
      in.segment_strokes.push_back(
          snake_stroke_series(*field, j * b.width / ny, 0.0, in.stroke_dt, n));
      taper_start(in.segment_strokes.back(), in.stroke_t0, in.stroke_dt, taper);
    }
  }
  return in;
}

}  // namespace basintwin::cfd
