#include "server/bridge/calibration_engine.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <stdexcept>

#include "server/calibration/calibrate.hpp"
#include "server/calibration/spec.hpp"
#include "server/core/interfaces.hpp"

namespace basintwin::server {

using nlohmann::json;

namespace {

// A stored run's channels as one table: every channel on the first one's time grid (a run's
// channels share it; a measured upload's must too).
io::TimeSeriesTable table_of(const std::vector<Channel>& channels, std::int64_t run_id) {
  if (channels.empty()) {
    throw std::invalid_argument("run " + std::to_string(run_id) + " has no channels");
  }
  io::TimeSeriesTable t;
  const Channel& first = channels.front();
  for (std::size_t k = 0; k < first.values.size(); ++k) {
    t.time.push_back(first.start_time + static_cast<double>(k) * first.dt);
  }
  for (const auto& c : channels) {
    if (c.values.size() != first.values.size() || c.dt != first.dt ||
        c.start_time != first.start_time) {
      throw std::invalid_argument("run " + std::to_string(run_id) + ": channel " + c.name +
                                  " is not sampled as " + first.name +
                                  " (a record's channels share one time grid)");
    }
    t.channels.push_back(c.name);
    t.columns.push_back(c.values);
  }
  return t;
}

calibration::SpecSources sources_of(const StoredRecords& records,
                                    const calibration::FloaterRegistry& registry, bool simulate) {
  calibration::SpecSources s;
  s.stored_run = [&records](std::int64_t id) {
    try {
      return table_of(records.run_channels(id), id);
    } catch (const ServiceError& e) {
      throw std::invalid_argument(e.what());
    }
  };
  s.stored_pair = [&records](std::int64_t batch) {
    try {
      return records.pair_runs(batch);
    } catch (const ServiceError& e) {
      throw std::invalid_argument(e.what());
    }
  };
  s.floater = [&registry](const std::string& id) { return registry.find(id); };
  s.floater_ids = [&registry] { return registry.ids(); };
  s.simulate_measurements = simulate;
  return s;
}

// Reads the spec (no base folder: a server reads no client files); throws SpecError.
calibration::CalibrationSpec read_spec(const std::string& spec_json,
                                       const calibration::SpecSources& sources,
                                       json* doc_out = nullptr) {
  const json doc = json::parse(spec_json, nullptr, false);
  if (doc.is_discarded()) throw SpecError("spec_json is not JSON", "spec_json");
  auto parsed = calibration::parse_calibration_spec(doc, std::nullopt, sources);
  if (!parsed.ok()) {
    throw SpecError(parsed.message(),
                    parsed.errors.empty() ? std::string("spec_json") : parsed.errors.front().field);
  }
  if (doc_out) *doc_out = doc;
  return std::move(*parsed.value);
}

}  // namespace

FitEngine::FitEngine(const std::filesystem::path& floaters_dir,
                     const std::filesystem::path& saved_dir)
    : registry_(floaters_dir, saved_dir) {}

CalibrationSummary FitEngine::check(const std::string& spec_json,
                                    const StoredRecords& records) const {
  json doc;
  const auto spec = read_spec(spec_json, sources_of(records, registry_, false), &doc);
  if (!calibration::is_saveable_floater_id(spec.calibrated_id)) {
    throw SpecError("calibrated_id = " + json(spec.calibrated_id).dump() +
                        " is not allowed: an id the server can save as a file name (1 to 100 of "
                        "A-Z a-z 0-9 . _ -, not starting with a dot)",
                    "calibrated_id");
  }
  CalibrationSummary s;
  s.name = spec.name;
  s.base_floater = spec.base.id;
  s.calibrated_floater = spec.calibrated_id;
  s.parameters = static_cast<int>(spec.parameters.size());
  s.targets = doc.contains("targets") ? static_cast<int>(doc["targets"].size()) : 0;
  s.cases = static_cast<int>(spec.cases.size());
  s.max_iterations = spec.solver.max_iterations;
  return s;
}

CalibrationOutput FitEngine::run(const std::string& spec_json, const StoredRecords& records,
                                 const CalibrationJob& job) {
  if (job.cancelled && job.cancelled()) throw std::runtime_error("cancelled");
  calibration::CalibrationSpec spec = read_spec(spec_json, sources_of(records, registry_, true));
  const int threads = std::max(1, job.threads);
  spec.solver.threads = spec.solver.threads > 0 ? std::min(spec.solver.threads, threads) : threads;
  const std::size_t n = spec.parameters.size();
  const std::size_t cases = spec.cases.size();
  const std::size_t per_iteration = (2 * n + 1) * cases;
  const std::size_t planned =
      cases * 2 + static_cast<std::size_t>(spec.solver.max_iterations) * per_iteration;
  const auto t0 = std::chrono::steady_clock::now();
  std::mutex mutex;
  json progress{{"stage", "initial"},
                {"iteration", 0},
                {"max_iterations", spec.solver.max_iterations},
                {"engine_runs", 0},
                {"engine_runs_per_iteration", per_iteration},
                {"engine_runs_planned", planned},
                {"threads", spec.solver.threads}};
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  calibration::CalibrateControl control;
  control.cancelled = job.cancelled;
  control.on_run = [&](std::size_t done) {
    json p;
    {
      std::lock_guard lock(mutex);
      progress["engine_runs"] = done;
      progress["elapsed_s"] = elapsed();
      p = progress;
    }
    if (job.on_progress) job.on_progress(p, false);
  };
  control.on_iteration = [&](const calibration::IterationRecord& r) {
    json p;
    {
      std::lock_guard lock(mutex);
      if (r.iteration == 0) progress["initial_cost"] = r.cost;
      progress["stage"] = "iterating";
      progress["iteration"] = r.iteration;
      progress["cost"] = r.cost;
      progress["gradient_max_norm"] = r.gradient_max_norm;
      progress["step_norm"] = r.step_norm;
      progress["step_accepted"] = r.step_accepted;
      progress["trust_region_radius"] = r.trust_region_radius;
      progress["engine_runs"] = r.engine_runs;
      progress["elapsed_s"] = elapsed();
      p = progress;
    }
    if (job.on_progress) job.on_progress(p, true);
  };
  calibration::CalibrationResult result;
  try {
    result = calibration::calibrate(spec, control);
  } catch (const calibration::CalibrationCancelled&) {
    throw std::runtime_error("cancelled");
  }
  CalibrationOutput out;
  out.failed = result.termination == "FAILURE";
  out.message = result.message;
  out.result = calibration::to_json(result);
  out.history = calibration::history_json(result);
  out.curves = calibration::curves_json(result, 2000);
  out.floater = result.calibrated_document;
  {
    std::lock_guard lock(mutex);
    progress["stage"] = "done";
    progress["iteration"] = result.iterations;
    progress["initial_cost"] = result.initial_cost;
    progress["cost"] = result.final_cost;
    progress["engine_runs"] = result.engine_runs;
    progress["termination"] = result.termination;
    progress["elapsed_s"] = elapsed();
    out.progress = progress;
  }
  return out;
}

std::optional<std::string> FitEngine::floater_definition(const std::string& id) const {
  const auto doc = registry_.find(id);
  if (!doc) return std::nullopt;
  return doc->dump();
}

std::string FitEngine::floater_taken(const std::string& id) const { return registry_.taken(id); }

void FitEngine::save_floater(const std::string& id, const json& definition) {
  registry_.save(id, definition);
}

}  // namespace basintwin::server
