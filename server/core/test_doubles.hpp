// Test doubles for the service's injected interfaces, used by the executor and core unit
// tests only (never linked into basintwin-server):
// - SineEngine: a deterministic "engine" whose one channel eta.WG1 is
//     eta(t) = A cos(w t - psi) + A^2 cos(2 (w t - psi)),  w = 2 pi / tp,
//   with A = focus_amplitude [m] and psi = phase_deg from the spec, so that a [0, 180]
//   pair separates exactly into odd = A cos(w t) and even = A^2 cos(2 w t). It reports
//   progress every step, honours cancellation, and can be told to fail or to block.
// - HalfSumAnalyzer: the two-phase separation odd = (X0 - X180)/2, even = (X0 + X180)/2 of
//   every channel, with a summary of the peaks.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numbers>
#include <stdexcept>
#include <string>
#include <thread>

#include "server/core/interfaces.hpp"
#include "server/core/spec.hpp"

namespace basintwin::server::testing {

// Spec fields read by SineEngine: at the SpecFields paths the focus amplitude [m] (> 0,
// default 0.05), Tp [s] (> 0, default 1) and the phase [deg] (default 0); at the top level
// duration [s] (default 2), dt [s] (default 0.01), step_sleep_us (wall-time pause per step,
// default 0), fail (a message: throw it after half the run), block (run until cancelled),
// throw_int (throw a non-std exception).
class SineEngine : public RunEngine {
 public:
  explicit SineEngine(std::string version = "sine-1") : version_(std::move(version)) {}

  std::string canonicalize(const std::string& spec_json) const override {
    const auto spec = nlohmann::json::parse(spec_json);
    for (const auto pointer : {SpecFields::kFocusAmplitude, SpecFields::kTp,
                               std::string_view("/duration"), std::string_view("/dt")}) {
      const nlohmann::json::json_pointer where{std::string(pointer)};
      if (!spec.contains(where)) continue;
      if (!spec.at(where).is_number() || !(spec.at(where).get<double>() > 0.0)) {
        throw SpecError(field_path(pointer) + " = " + spec.at(where).dump() +
                            " is not allowed; it must be a number > 0",
                        field_path(pointer));
      }
    }
    return spec_json;
  }

  // One sample per step of the run's one channel, 8 bytes each; "samples_field" names it.
  RunEstimate estimate(const std::string& spec_json) const override {
    const auto spec = nlohmann::json::parse(spec_json);
    RunEstimate cost;
    cost.samples = std::llround(spec.value("duration", 2.0) / spec.value("dt", 0.01)) + 1;
    cost.bytes = 8.0 * static_cast<double>(cost.samples);
    cost.samples_detail = "duration / dt + 1";
    cost.samples_field = cost.bytes_field = "duration";
    cost.bytes_detail = "8 bytes a sample";
    return cost;
  }

  RunOutput run(const std::string& spec_json, const RunContext& context) override {
    runs_started.fetch_add(1);
    if (on_start) on_start(spec_json);
    const auto spec = nlohmann::json::parse(spec_json);
    const auto number = [&](std::string_view pointer, double fallback) {
      const nlohmann::json::json_pointer where{std::string(pointer)};
      return spec.contains(where) ? spec.at(where).get<double>() : fallback;
    };
    const double amplitude = number(SpecFields::kFocusAmplitude, 0.05);
    const double omega = 2.0 * std::numbers::pi / number(SpecFields::kTp, 1.0);
    const double psi = number(SpecFields::kPhase, 0.0) * std::numbers::pi / 180.0;
    const double duration = spec.value("duration", 2.0);
    const double dt = spec.value("dt", 0.01);
    const auto pause = std::chrono::microseconds(spec.value("step_sleep_us", 0));
    const auto steps = static_cast<std::size_t>(std::llround(duration / dt)) + 1;
    if (spec.value("throw_int", false)) throw 42;

    Channel eta{"eta.WG1", 0.0, dt, {}};
    eta.values.reserve(steps);
    for (std::size_t i = 0; i < steps; ++i) {
      if (context.cancelled()) throw std::runtime_error("cancelled");
      const double theta = omega * static_cast<double>(i) * dt - psi;
      eta.values.push_back(amplitude * std::cos(theta) +
                           amplitude * amplitude * std::cos(2.0 * theta));
      context.report_progress(static_cast<double>(i + 1) / static_cast<double>(steps));
      if (i == steps / 2 && spec.contains("fail")) {
        throw std::runtime_error(spec["fail"].get<std::string>());
      }
      if (pause.count() > 0) std::this_thread::sleep_for(pause);
    }
    if (spec.value("block", false)) {
      const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
      while (!context.cancelled()) {
        if (std::chrono::steady_clock::now() > give_up) {
          throw std::runtime_error("blocked run was never cancelled");
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      throw std::runtime_error("cancelled");
    }
    return {{eta}, ""};
  }

  std::string version() const override { return version_; }

  std::atomic<int> runs_started{0};
  // Called at the start of every run (on the worker thread), e.g. to hold runs at a barrier.
  std::function<void(const std::string& spec_json)> on_start;

 private:
  std::string version_;
};

class HalfSumAnalyzer : public PairAnalyzer {
 public:
  DecompositionOutput analyze(const std::vector<PhaseMember>& members) override {
    calls.fetch_add(1);
    if (members.size() != 2 || members[0].phase_deg != 0.0 || members[1].phase_deg != 180.0) {
      throw std::invalid_argument("HalfSumAnalyzer decomposes [0, 180] pairs only");
    }
    DecompositionOutput output;
    nlohmann::json summary = nlohmann::json::object();
    for (const Channel& crest : members[0].channels) {
      const auto trough = std::find_if(members[1].channels.begin(), members[1].channels.end(),
                                       [&](const Channel& c) { return c.name == crest.name; });
      if (trough == members[1].channels.end()) continue;
      const std::size_t n = std::min(crest.values.size(), trough->values.size());
      Channel odd{crest.name + ".odd", crest.start_time, crest.dt, std::vector<double>(n)};
      Channel even{crest.name + ".even", crest.start_time, crest.dt, std::vector<double>(n)};
      double odd_peak = 0.0;
      double even_peak = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        odd.values[i] = 0.5 * (crest.values[i] - trough->values[i]);
        even.values[i] = 0.5 * (crest.values[i] + trough->values[i]);
        odd_peak = std::max(odd_peak, std::abs(odd.values[i]));
        even_peak = std::max(even_peak, std::abs(even.values[i]));
      }
      summary[crest.name] = {{"odd_peak", odd_peak}, {"even_peak", even_peak}};
      output.parts.push_back(std::move(odd));
      output.parts.push_back(std::move(even));
    }
    output.summary_json = summary.dump();
    return output;
  }
  std::string version() const override { return "half-sum-1"; }

  std::atomic<int> calls{0};
};

}  // namespace basintwin::server::testing
