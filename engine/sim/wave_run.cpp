#include "engine/sim/wave_run.hpp"

#include <cmath>
#include <stdexcept>

#include "engine/waves/dispersion.hpp"
#include "engine/waves/focused_group.hpp"
#include "engine/waves/interrupt.hpp"

namespace basintwin::sim {
namespace {

void check_cancelled(const RunControl& control) {
  if (control.cancelled && control.cancelled()) throw RunCancelled();
}

}  // namespace

WaveModelInputs wave_model_inputs(const cases::CaseSpec& spec) {
  WaveModelInputs in;
  in.basin.depth = spec.basin.depth;
  in.basin.hinge_height = spec.basin.hinge_height;
  in.basin.width = spec.basin.width;
  in.basin.length = spec.basin.length;
  const cases::WaveSpec& w = spec.wave;
  in.options.second_order = w.second_order;
  in.options.generation = w.generation;
  in.options.stretching = w.stretching;
  if (w.type == cases::WaveType::kFocused) {
    waves::FocusedGroupParams p;
    p.hs = w.hs;
    p.tp = w.tp;
    p.gamma = w.gamma;
    p.focus_amplitude = w.focus_amplitude;
    p.focus_x = w.focus_x;
    p.focus_y = w.focus_y;
    p.focus_time = w.focus_time;
    p.phase_shift_deg = w.phase_deg;
    p.spreading_deg = w.spreading_deg;
    p.f_min_hz = w.f_min_hz;
    p.f_max_hz = w.f_max_hz;
    p.n_frequencies = w.n_frequencies;
    p.n_directions = w.n_directions;
    in.components = waves::focused_group_components(p, in.basin);
  } else if (w.type == cases::WaveType::kRegular) {
    in.components =
        waves::regular_wave_components(w.height, w.period, w.direction_deg, w.phase_deg, in.basin);
  } else if (w.type == cases::WaveType::kComponents) {
    // User components, each shifted by the run's phase psi (docs/conventions.md).
    constexpr double kDeg = 3.14159265358979323846 / 180.0;
    for (const auto& c : w.components) {
      waves::LinearComponent l;
      l.omega = c.omega;
      l.k = waves::wave_number(c.omega, in.basin.depth);
      l.amplitude = c.amplitude;
      l.direction = c.direction_deg * kDeg;
      l.phase = (c.phase_deg + w.phase_deg) * kDeg;
      in.components.push_back(l);
    }
  }
  return in;
}

std::unique_ptr<waves::WaveField> make_wave_field(const cases::CaseSpec& spec) {
  WaveModelInputs in = wave_model_inputs(spec);
  if (in.components.empty()) return nullptr;
  return std::make_unique<waves::WaveField>(std::move(in.components), in.basin, in.options);
}

void append_wave_channels(const cases::CaseSpec& spec, const waves::WaveField* field, double dt,
                          std::size_t n, RunOutput& out, const std::function<void()>& after_each) {
  for (const auto& name : spec.gauges) {
    const cases::Gauge* gauge = spec.basin.find_gauge(name);
    if (gauge == nullptr || !gauge->present) {
      throw std::invalid_argument("gauges: \"" + name +
                                  "\" is not a gauge with a position in basin " + spec.basin.id);
    }
    out.add("eta." + name, field ? field->elevation_series(gauge->x, gauge->y, 0.0, dt, n)
                                 : std::vector<double>(n, 0.0));
    if (after_each) after_each();
  }
  if (field != nullptr && spec.wave.generation != cases::Generation::kIdeal) {
    out.add("paddle.stroke", field->paddle_stroke_series(0.0, dt, n));
    if (after_each) after_each();
  }
}

RunOutput run_wave_only(const cases::CaseSpec& spec, const RunControl& control) {
  RunOutput out;
  out.engine_version = engine_version();
  out.start_time = 0.0;
  out.dt = 1.0 / spec.output_rate_hz;
  const auto n = static_cast<std::size_t>(std::llround(spec.duration * spec.output_rate_hz)) + 1;

  check_cancelled(control);
  const waves::InterruptScope interrupt(interrupt_hook(control));
  const auto field = make_wave_field(spec);
  const bool has_paddle = field != nullptr && spec.wave.generation != cases::Generation::kIdeal;
  // Work units: the precomputation counts as one, then one per gauge and the paddle.
  const double units = 1.0 + static_cast<double>(spec.gauges.size()) + (has_paddle ? 1.0 : 0.0);
  double done = 1.0;
  auto report = [&] {
    if (control.progress) control.progress(done / units);
  };
  report();
  check_cancelled(control);
  append_wave_channels(spec, field.get(), out.dt, n, out, [&] {
    done += 1.0;
    report();
    check_cancelled(control);
  });
  return out;
}

}  // namespace basintwin::sim
