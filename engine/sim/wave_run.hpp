// A wave-only run of a case: the case's wave field, sampled at its gauges and its paddle at
// the output rate. run_case (run.hpp) calls it for a case without a floater.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "engine/cases/case_spec.hpp"
#include "engine/sim/run.hpp"
#include "engine/waves/wave_field.hpp"

namespace basintwin::sim {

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
