// The run entry point of the engine: a case in, sampled channels out. run_case picks the
// model from the case (wave-only, coupled floater, or a driven floater); the models
// themselves live in wave_run.hpp, floater_run.hpp and driver_run.hpp. This is what
// `basintwin-server simulate`, the server's workers and the calibration call.
#pragma once

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/cases/case_spec.hpp"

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

// One output channel: its name (docs/conventions.md) and its samples on the run's grid.
struct OutputChannel {
  std::string name;
  std::vector<double> samples;
};

// Uniformly sampled channels of one run, in the order the run writes them.
struct RunOutput {
  double start_time = 0.0;              // time of the first sample [s]
  double dt = 0.0;                      // sampling interval [s]
  std::vector<OutputChannel> channels;  // of equal lengths
  std::string engine_version;

  std::size_t samples() const { return channels.empty() ? 0 : channels.front().samples.size(); }
  // The samples of the channel of that name, or nullptr.
  const std::vector<double>* find(const std::string& name) const;
  // The channels' names, in order.
  std::vector<std::string> names() const;
  void add(std::string name, std::vector<double> samples);
};

// The one entry point for a case: wave-only when the case has no floater (wave_run.hpp),
// coupled when its driver is free, the default (floater_run.hpp), driven for prescribed,
// fixed and mooring_only (driver_run.hpp). Throws std::invalid_argument for a bad case or
// floater, std::runtime_error when a run diverges, RunCancelled on request.
RunOutput run_case(const cases::CaseSpec& spec, const RunControl& control = {});

}  // namespace basintwin::sim
