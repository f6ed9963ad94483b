#include "server/core/submissions.hpp"

#include <algorithm>
#include <cmath>

#include "server/core/errors.hpp"
#include "server/core/spec.hpp"

namespace basintwin::server {

namespace {

using nlohmann::json;

// Values per sweep list; a sweep of three full lists is then at most 64^3 combinations
// before max_runs_per_batch applies.
constexpr std::size_t kMaxSweepValues = 64;

// Sorted copy of a requested phase list, which must be one of the two allowed sets.
std::vector<double> checked_phases(std::vector<double> phases) {
  std::sort(phases.begin(), phases.end());
  if (phases != kPairPhases && phases != kFourPhases) {
    throw invalid_argument("phases_deg", phase_list_text(phases),
                           "allowed [0, 180] (a pair) or [0, 90, 180, 270] (a four-phase set)");
  }
  return phases;
}

BatchKind group_kind(const std::vector<double>& phases) {
  return phases.size() == 4 ? BatchKind::kFourPhase : BatchKind::kPair;
}

}  // namespace

NewRun Submissions::prepare_run(const json& spec, int group_index, const std::string& case_name,
                                std::string_view field) {
  NewRun run;
  run.group_index = group_index;
  run.case_name = case_name;
  run.phase_deg = phase_of(spec);
  return finish_run(
      std::move(run),
      [&] { return engine_.canonicalize(canonical_json(with_named_floater(spec))); }, field);
}

json Submissions::with_named_floater(const json& spec) const {
  if (!floater_lookup_ || !spec.is_object()) return spec;
  const auto it = spec.find("floater");
  if (it == spec.end() || !it->is_string()) return spec;
  const auto definition = floater_lookup_(it->get<std::string>());
  if (!definition) return spec;
  json out = spec;
  out["floater"] = json::parse(*definition);
  return out;
}

NewRun Submissions::prepare_variant(const json& base, const std::vector<SpecEdit>& edits,
                                    double phase_deg, int group_index, const std::string& case_name,
                                    std::string_view field) {
  NewRun run;
  run.group_index = group_index;
  run.case_name = case_name;
  run.phase_deg = phase_deg;
  return finish_run(
      std::move(run),
      [&] { return engine_.canonicalize_variant(canonical_json(with_named_floater(base)), edits); },
      field);
}

NewRun Submissions::finish_run(NewRun run, const std::function<std::string()>& canonicalize,
                               std::string_view field) {
  try {
    run.spec_json = canonicalize();
  } catch (const SpecError& e) {
    throw ServiceError(ErrorCode::kInvalidArgument, std::string(field) + ": " + e.what(),
                       e.field());
  } catch (const std::invalid_argument& e) {
    throw ServiceError(ErrorCode::kInvalidArgument, std::string(field) + ": " + e.what());
  } catch (const std::exception& e) {
    throw ServiceError(ErrorCode::kInvalidArgument,
                       std::string(field) + ": the engine refused the spec: " + e.what());
  }
  admit(run.spec_json, field);
  run.spec_hash = sha256_hex(run.spec_json);
  run.engine_version = engine_.version_of(run.spec_json);
  return run;
}

void Submissions::admit(const std::string& canonical_spec, std::string_view field) const {
  RunEstimate cost;
  try {
    cost = engine_.estimate(canonical_spec);
  } catch (const std::exception& e) {
    throw ServiceError(ErrorCode::kInvalidArgument,
                       std::string(field) + ": the engine cannot estimate the run: " + e.what());
  }
  if (cost.samples > options_.max_run_samples) {
    throw ServiceError(ErrorCode::kInvalidArgument,
                       std::string(field) + ": " + cost.samples_field + ": the run would record " +
                           std::to_string(cost.samples) + " samples (" + cost.samples_detail +
                           "), more than this server's limit of " +
                           std::to_string(options_.max_run_samples) +
                           " (serve --max-run-samples); its CPU time would be about " +
                           format_number(std::round(cost.seconds)) + " s",
                       cost.samples_field);
  }
  if (cost.bytes > options_.max_run_bytes) {
    throw ServiceError(ErrorCode::kInvalidArgument,
                       std::string(field) + ": " + cost.bytes_field +
                           ": the run would need about " + format_number(cost.bytes / 1e6) +
                           " MB (" + cost.bytes_detail + "), more than this server's limit of " +
                           format_number(options_.max_run_bytes / 1e6) +
                           " MB (serve --max-run-bytes); its CPU time would be about " +
                           format_number(std::round(cost.seconds)) + " s",
                       cost.bytes_field);
  }
}

json Submissions::parse_case(const std::string& text, std::string_view field) const {
  try {
    return parse_spec(text, field);
  } catch (const ServiceError&) {
    if (json::accept(text)) throw;  // JSON, but not an object: parse_spec says so
    try {
      (void)engine_.canonicalize(text);
    } catch (const SpecError& e) {
      if (!e.field().empty() && e.field() != field && e.field() != "spec_json") {
        throw ServiceError(ErrorCode::kInvalidArgument, std::string(field) + ": " + e.what(),
                           e.field());
      }
    } catch (const std::exception&) {
      // An engine that cannot read the text either: parse_spec's error stands.
    }
    throw;
  }
}

StoredSubmission Submissions::store_batch(const NewBatch& batch, std::vector<NewRun> runs,
                                          bool fresh) {
  if (static_cast<int>(runs.size()) > options_.max_runs_per_batch) {
    throw invalid_argument("runs", std::to_string(runs.size()),
                           "one submission may create at most " +
                               std::to_string(options_.max_runs_per_batch) + " runs");
  }
  int reused = 0;
  if (!fresh) {
    for (auto& run : runs) {
      run.reused_from = store_.find_reusable_run(run.spec_hash, run.engine_version, run.spec_json);
      if (run.reused_from) ++reused;
    }
  }
  const auto created = store_.create_batch(batch, runs, options_.max_queued_runs);
  if (!created) {
    throw resource_exhausted("the queue is full: " + std::to_string(store_.count_queued()) +
                             " runs are QUEUED and this submission adds " +
                             std::to_string(runs.size() - reused) + "; the limit is " +
                             std::to_string(options_.max_queued_runs) +
                             " (max_queued_runs); retry when runs have finished");
  }
  return StoredSubmission{*created, reused};
}

StoredSubmission Submissions::submit_run(const SubmitRunRequest& request) {
  json spec = parse_case(request.spec_json, "spec_json");
  // An absent phase is crest-focused; writing it out makes both the same canonical spec
  // (and the same as the crest twin of a pair).
  apply_phase(spec, phase_of(spec));
  NewBatch batch;
  batch.kind = BatchKind::kSingle;
  batch.phases_deg = {phase_of(spec)};
  batch.group_count = 1;
  batch.label = request.label.empty() ? case_name_of(spec) : request.label;
  batch.request_json = json{{"kind", "single"}, {"spec", spec}, {"fresh", request.fresh}}.dump();
  return store_batch(batch, {prepare_run(spec, 0, case_name_of(spec), "spec_json")}, request.fresh);
}

StoredSubmission Submissions::submit_pair(const SubmitPairRequest& request) {
  if (request.base_specs_json.empty()) {
    throw invalid_argument("base_specs_json", "[]", "give at least one base case");
  }
  const auto phases = checked_phases(request.phases_deg);
  NewBatch batch;
  batch.kind = group_kind(phases);
  batch.phases_deg = phases;
  batch.group_count = static_cast<int>(request.base_specs_json.size());
  std::vector<NewRun> runs;
  json bases = json::array();
  std::string names;
  for (std::size_t g = 0; g < request.base_specs_json.size(); ++g) {
    const std::string field = "base_specs_json[" + std::to_string(g) + "]";
    json spec = parse_case(request.base_specs_json[g], field);
    bases.push_back(spec);
    const std::string name = case_name_of(spec);
    names += (g ? "+" : "") + name;
    for (const double phase : phases) {
      apply_phase(spec, phase);
      runs.push_back(prepare_run(spec, static_cast<int>(g), name, field));
    }
  }
  batch.label =
      request.label.empty() ? names + " " + std::string(to_string(batch.kind)) : request.label;
  batch.request_json = json{
      {"kind", to_string(batch.kind)},
      {"phases_deg", phases},
      {"bases", bases},
      {"fresh",
       request.fresh}}.dump();
  return store_batch(batch, std::move(runs), request.fresh);
}

StoredSubmission Submissions::submit_sweep(const SubmitSweepRequest& request) {
  const json base = parse_case(request.base_spec_json, "base_spec_json");
  const auto phases = checked_phases(request.phases_deg);
  struct Axis {
    SweepParameter parameter;
    const char* field;
    const std::vector<double>* values;
  };
  const std::vector<Axis> all_axes{
      {SweepParameter::kSteepnessScale, "steepness_scales", &request.steepness_scales},
      {SweepParameter::kSpreadingDeg, "spreading_deg", &request.spreading_deg},
      {SweepParameter::kTp, "tp_s", &request.tp_s}};
  std::vector<Axis> axes;
  std::size_t combinations = 1;
  for (const auto& axis : all_axes) {
    if (axis.values->empty()) continue;
    if (axis.values->size() > kMaxSweepValues) {
      throw invalid_argument(axis.field, std::to_string(axis.values->size()) + " values",
                             "at most " + std::to_string(kMaxSweepValues) + " values per list");
    }
    axes.push_back(axis);
    combinations *= axis.values->size();
  }
  if (axes.empty()) {
    throw invalid_argument("steepness_scales, spreading_deg, tp_s", "all empty",
                           "a sweep needs at least one value to vary");
  }
  if (combinations * phases.size() > static_cast<std::size_t>(options_.max_runs_per_batch)) {
    throw invalid_argument("sweep",
                           std::to_string(combinations) + " combinations x " +
                               std::to_string(phases.size()) + " phases",
                           "one submission may create at most " +
                               std::to_string(options_.max_runs_per_batch) + " runs");
  }
  const std::string base_name = case_name_of(base);
  std::vector<NewRun> runs;
  std::vector<std::size_t> index(axes.size(), 0);
  for (std::size_t c = 0; c < combinations; ++c) {
    // Mixed-radix counter over the axes: combination c picks index[a] on axis a.
    std::size_t rest = c;
    for (std::size_t a = axes.size(); a-- > 0;) {
      index[a] = rest % axes[a].values->size();
      rest /= axes[a].values->size();
    }
    std::vector<SpecEdit> edits;
    std::string suffix;
    for (std::size_t a = 0; a < axes.size(); ++a) {
      const double value = (*axes[a].values)[index[a]];
      const std::string field = std::string(axes[a].field) + "[" + std::to_string(index[a]) + "]";
      edits.push_back(sweep_edit(base, axes[a].parameter, value, field));
      if (a > 0) suffix += ',';
      suffix += to_string(axes[a].parameter);
      suffix += '=';
      suffix += format_number(value);
    }
    const std::string name = base_name + "[" + suffix + "]";
    for (const double phase : phases) {
      std::vector<SpecEdit> with_phase = edits;
      with_phase.push_back(phase_edit(phase));
      runs.push_back(
          prepare_variant(base, with_phase, phase, static_cast<int>(c), name, "base_spec_json"));
    }
  }
  NewBatch batch;
  batch.kind = BatchKind::kSweep;
  batch.phases_deg = phases;
  batch.group_count = static_cast<int>(combinations);
  batch.label = request.label.empty() ? base_name + " sweep" : request.label;
  batch.request_json = json{
      {"kind", "sweep"},
      {"base", base},
      {"steepness_scales", request.steepness_scales},
      {"spreading_deg", request.spreading_deg},
      {"tp_s", request.tp_s},
      {"phases_deg", phases},
      {"fresh",
       request.fresh}}.dump();
  return store_batch(batch, std::move(runs), request.fresh);
}

}  // namespace basintwin::server
