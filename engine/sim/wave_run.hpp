// A wave-only run of a case: the case's wave field, sampled at its gauges and its paddle at
// the output rate. This is what `basintwin-server simulate` and the server's workers call
// until the floater engine joins the run (issue 4).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "engine/cases/case_spec.hpp"
#include "engine/waves/wave_field.hpp"

namespace basintwin::sim {

// The engine's version as stored with every result: results are reused only for the same
// canonical spec and the same engine version, so bump kPhysicsRevision whenever a change
// alters any output number.
inline constexpr int kPhysicsRevision = 3;
std::string engine_version();

// Progress and cancellation hooks of a run; both optional.
struct RunControl {
  // Called with the fraction of the work done, in [0, 1], increasing.
  std::function<void(double fraction)> progress;
  // Polled between pieces of work; true stops the run with RunCancelled.
  std::function<bool()> cancelled;
};

// Thrown when RunControl::cancelled asked the run to stop.
struct RunCancelled : std::runtime_error {
  RunCancelled() : std::runtime_error("run cancelled") {}
};

// The hook a run installs (waves::InterruptScope) for the wave field's setup and series
// loops: polls control.cancelled and throws RunCancelled; empty without a cancelled hook.
std::function<void()> interrupt_hook(const RunControl& control);

// Uniformly sampled channels of one run (docs/conventions.md names).
struct RunOutput {
  double start_time = 0.0;  // time of the first sample [s]
  double dt = 0.0;          // sampling interval [s]
  std::vector<std::string> names;
  std::vector<std::vector<double>> channels;  // channels[i] is names[i], equal lengths
  std::string engine_version;

  std::size_t samples() const { return channels.empty() ? 0 : channels.front().size(); }
  const std::vector<double>* find(const std::string& name) const;
};

// The wave model inputs of a case (components, basin, options). Still water gives no
// components. Throws std::invalid_argument naming the field if the case is inconsistent.
struct WaveModelInputs {
  std::vector<waves::LinearComponent> components;
  waves::Basin basin;
  waves::WaveModelOptions options;
};
WaveModelInputs wave_model_inputs(const cases::CaseSpec& spec);

// The case's wave field (nullptr for still water).
std::unique_ptr<waves::WaveField> make_wave_field(const cases::CaseSpec& spec);

// Appends the wave channels every run records: eta.<gauge> for each of the case's gauges
// (zeros when field is nullptr, still water) and paddle.stroke unless there is no field or
// the generation is `ideal`, sampled at 0, dt, ..., (n - 1) dt. `after_each` (optional) runs
// after each channel (cancellation checks, progress). Throws std::invalid_argument for a
// gauge the basin has no position for.
void append_wave_channels(const cases::CaseSpec& spec, const waves::WaveField* field, double dt,
                          std::size_t n, RunOutput& out,
                          const std::function<void()>& after_each = {});

// Runs the case wave-only: channels eta.<gauge> for every recorded gauge, and
// paddle.stroke unless the generation is `ideal` (no paddle) or the water is still.
// Samples at t = 0, 1/rate, ..., duration (round(duration * rate) + 1 samples).
RunOutput run_wave_only(const cases::CaseSpec& spec, const RunControl& control = {});

}  // namespace basintwin::sim
