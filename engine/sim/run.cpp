#include "engine/sim/run.hpp"

#include "engine/sim/driver_run.hpp"
#include "engine/sim/floater_run.hpp"
#include "engine/sim/wave_run.hpp"

namespace basintwin::sim {

std::string engine_version() {
#ifdef BASINTWIN_VERSION
  const std::string version = BASINTWIN_VERSION;
#else
  const std::string version = "0.0.0";
#endif
  return "basintwin-engine " + version + " physics " + std::to_string(kPhysicsRevision);
}

std::function<void()> interrupt_hook(const RunControl& control) {
  if (!control.cancelled) return {};
  return [&control] {
    if (control.cancelled()) throw RunCancelled();
  };
}

const std::vector<double>* RunOutput::find(const std::string& name) const {
  for (const auto& channel : channels) {
    if (channel.name == name) return &channel.samples;
  }
  return nullptr;
}

std::vector<std::string> RunOutput::names() const {
  std::vector<std::string> out;
  out.reserve(channels.size());
  for (const auto& channel : channels) out.push_back(channel.name);
  return out;
}

void RunOutput::add(std::string name, std::vector<double> samples) {
  channels.push_back(OutputChannel{std::move(name), std::move(samples)});
}

RunOutput run_case(const cases::CaseSpec& spec, const RunControl& control) {
  const auto f = case_floater(spec);
  if (!f) {
    if (spec.driver.mode != cases::DriverMode::kFree) {
      throw std::invalid_argument("driver.mode = \"" + cases::to_string(spec.driver.mode) +
                                  "\" is not allowed without a floater");
    }
    return run_wave_only(spec, control);
  }
  if (spec.driver.mode != cases::DriverMode::kFree) return run_driven(spec, *f, control);
  return run_floater(spec, *f, control);
}

}  // namespace basintwin::sim
