#include "server/api/convert.hpp"

#include <nlohmann/json.hpp>

#include "server/api/summary.hpp"

namespace basintwin::server {

v1::RunState to_proto(RunState state) {
  switch (state) {
    case RunState::kQueued:
      return v1::RUN_STATE_QUEUED;
    case RunState::kRunning:
      return v1::RUN_STATE_RUNNING;
    case RunState::kSucceeded:
      return v1::RUN_STATE_SUCCEEDED;
    case RunState::kFailed:
      return v1::RUN_STATE_FAILED;
    case RunState::kCancelled:
      return v1::RUN_STATE_CANCELLED;
  }
  return v1::RUN_STATE_UNSPECIFIED;
}

v1::BatchKind to_proto(BatchKind kind) {
  switch (kind) {
    case BatchKind::kSingle:
      return v1::BATCH_KIND_SINGLE;
    case BatchKind::kPair:
      return v1::BATCH_KIND_PAIR;
    case BatchKind::kFourPhase:
      return v1::BATCH_KIND_FOUR_PHASE;
    case BatchKind::kSweep:
      return v1::BATCH_KIND_SWEEP;
  }
  return v1::BATCH_KIND_UNSPECIFIED;
}

std::optional<RunState> from_proto(v1::RunState state) {
  switch (state) {
    case v1::RUN_STATE_QUEUED:
      return RunState::kQueued;
    case v1::RUN_STATE_RUNNING:
      return RunState::kRunning;
    case v1::RUN_STATE_SUCCEEDED:
      return RunState::kSucceeded;
    case v1::RUN_STATE_FAILED:
      return RunState::kFailed;
    case v1::RUN_STATE_CANCELLED:
      return RunState::kCancelled;
    default:
      return std::nullopt;
  }
}

std::optional<BatchKind> from_proto(v1::BatchKind kind) {
  switch (kind) {
    case v1::BATCH_KIND_SINGLE:
      return BatchKind::kSingle;
    case v1::BATCH_KIND_PAIR:
      return BatchKind::kPair;
    case v1::BATCH_KIND_FOUR_PHASE:
      return BatchKind::kFourPhase;
    case v1::BATCH_KIND_SWEEP:
      return BatchKind::kSweep;
    default:
      return std::nullopt;
  }
}

ListOrder from_proto(v1::ListOrder order) {
  return order == v1::LIST_ORDER_NEWEST_FIRST ? ListOrder::kNewestFirst : ListOrder::kOldestFirst;
}

void to_proto(const RunRecord& run, v1::Run* out) {
  out->set_id(run.id);
  out->set_batch_id(run.batch_id);
  out->set_group_index(run.group_index);
  out->set_case_name(run.case_name);
  out->set_phase_deg(run.phase_deg);
  out->set_source(run.source == RunSource::kMeasured ? v1::RUN_SOURCE_MEASURED
                                                     : v1::RUN_SOURCE_SIMULATED);
  out->set_spec_json(run.spec_json);
  out->set_spec_hash(run.spec_hash);
  out->set_engine_version(run.engine_version);
  out->set_state(to_proto(run.state));
  out->set_progress(run.progress);
  out->set_error(run.error);
  out->set_created_at_unix_ms(run.created_at);
  out->set_started_at_unix_ms(run.started_at.value_or(0));
  out->set_finished_at_unix_ms(run.finished_at.value_or(0));
  out->set_reused_from_run_id(run.reused_from.value_or(0));
  out->set_attempts(run.attempts);
  out->set_worker(run.lease_worker);
  out->set_lease_expires_at_unix_ms(
      run.state == RunState::kRunning ? run.lease_expires_at.value_or(0) : 0);
  out->set_executor_job(run.executor_job);
  out->set_version(run.version);
}

void to_proto(const BatchRecord& batch, v1::Batch* out) {
  out->set_id(batch.id);
  out->set_kind(to_proto(batch.kind));
  out->set_label(batch.label);
  for (const double phase : batch.phases_deg) out->add_phases_deg(phase);
  out->set_group_count(batch.group_count);
  out->set_state(to_proto(batch.state));
  out->set_progress(batch.progress);
  out->set_created_at_unix_ms(batch.created_at);
  out->set_finished_at_unix_ms(batch.finished_at.value_or(0));
  for (const auto id : batch.run_ids) out->add_run_ids(id);
  out->set_request_json(batch.request_json);
}

void to_proto(const ChannelInfo& info, v1::ChannelInfo* out) {
  out->set_name(info.name);
  out->set_start_time_s(info.start_time);
  out->set_dt_s(info.dt);
  out->set_sample_count(info.sample_count);
  out->set_checksum(info.checksum);
}

void to_proto(const DecompositionRecord& record, const std::vector<ChannelInfo>& parts,
              v1::Decomposition* out) {
  out->set_batch_id(record.batch_id);
  out->set_group_index(record.group_index);
  out->set_state(record.state == DecompositionState::kSucceeded ? v1::DECOMPOSITION_STATE_SUCCEEDED
                 : record.state == DecompositionState::kFailed  ? v1::DECOMPOSITION_STATE_FAILED
                                                                : v1::DECOMPOSITION_STATE_PENDING);
  for (const auto id : record.run_ids) out->add_run_ids(id);
  for (const double phase : record.phases_deg) out->add_phases_deg(phase);
  out->set_analyzer_version(record.analyzer_version);
  // summary_json is deprecated (runs.proto) and still filled for one release.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
  out->set_summary_json(record.summary_json);
#pragma GCC diagnostic pop
  summary_from_json(record.summary_json, out->mutable_summary());
  for (const auto& part : parts) to_proto(part, out->add_parts());
  out->set_finished_at_unix_ms(record.finished_at.value_or(0));
  out->set_error(record.error);
}

void decomposition_to_proto(ServiceCore& core, std::int64_t batch_id, int group_index,
                            v1::Decomposition* out) {
  const DecompositionRecord record = core.decomposition_record(batch_id, group_index);
  const std::vector<ChannelInfo> parts = record.state == DecompositionState::kSucceeded
                                             ? core.decomposition_parts(batch_id, group_index)
                                             : std::vector<ChannelInfo>{};
  to_proto(record, parts, out);
}

void to_proto(const ChannelComparison& comparison, v1::ChannelComparison* out) {
  out->set_channel(comparison.channel);
  out->set_nrmse(comparison.metrics.nrmse);
  out->set_correlation(comparison.metrics.correlation);
  out->set_peak_ratio(comparison.metrics.peak_ratio);
  out->set_lag_s(comparison.metrics.lag_s);
  out->set_samples(comparison.samples);
  out->set_correlation_at_lag(comparison.metrics.correlation_at_lag);
  out->set_start_time_s(comparison.start_time_s);
  out->set_end_time_s(comparison.end_time_s);
  out->set_peak_a(comparison.metrics.reference_peak);
  out->set_peak_b(comparison.metrics.other_peak);
  out->set_rms_diff(comparison.metrics.rms_difference);
  out->set_unit(comparison.unit);
  out->set_negligible(comparison.negligible);
}

SubmitRunRequest from_proto(const v1::SubmitRunRequest& request) {
  return {.spec_json = request.spec_json(), .fresh = request.fresh(), .label = request.label()};
}

SubmitPairRequest from_proto(const v1::SubmitPairRequest& request) {
  SubmitPairRequest out;
  out.base_specs_json.assign(request.base_specs_json().begin(), request.base_specs_json().end());
  if (!request.phases_deg().empty()) {
    out.phases_deg.assign(request.phases_deg().begin(), request.phases_deg().end());
  }
  out.fresh = request.fresh();
  out.label = request.label();
  return out;
}

SubmitSweepRequest from_proto(const v1::SubmitSweepRequest& request) {
  SubmitSweepRequest out;
  out.base_spec_json = request.base_spec_json();
  out.steepness_scales.assign(request.steepness_scales().begin(), request.steepness_scales().end());
  out.spreading_deg.assign(request.spreading_deg().begin(), request.spreading_deg().end());
  out.tp_s.assign(request.tp_s().begin(), request.tp_s().end());
  if (!request.phases_deg().empty()) {
    out.phases_deg.assign(request.phases_deg().begin(), request.phases_deg().end());
  }
  out.fresh = request.fresh();
  out.label = request.label();
  return out;
}

void to_proto(const CaseSummary& s, v1::CaseSummary* out) {
  out->set_name(s.name);
  out->set_family(s.family);
  out->set_wave_type(s.wave_type);
  out->set_hs_m(s.hs_m);
  out->set_eta_peak_m(s.eta_peak_m);
  out->set_tp_s(s.tp_s);
  out->set_phase_deg(s.phase_deg);
  out->set_spreading_deg(s.spreading_deg);
  out->set_kp_deep_rad_per_m(s.kp_deep_rad_per_m);
  out->set_kp_finite_rad_per_m(s.kp_finite_rad_per_m);
  out->set_kp_eta_peak(s.kp_eta_peak);
  out->set_kp_h(s.kp_h);
  out->set_steepness(s.steepness);
  out->set_depth_m(s.depth_m);
  out->set_focus_time_s(s.focus_time_s);
}

void to_proto(const std::vector<CaseSummary>& rows, v1::ListCasesResponse* out) {
  for (const auto& row : rows) to_proto(row, out->add_cases());
}

void to_proto(const CatalogCase& entry, v1::GetCaseResponse* out) {
  to_proto(entry.summary, out->mutable_summary());
  out->set_spec_json(entry.spec_json);
  out->set_explicit_spec_json(entry.explicit_spec_json);
}

void to_proto(const ValidatedCase& validated, v1::ValidateCaseResponse* out) {
  out->set_canonical_spec_json(validated.canonical_spec_json);
  out->set_case_name(validated.case_name);
  to_proto(validated.summary, out->mutable_summary());
}

CompareRequest from_proto(const v1::CompareRunsRequest& request) {
  CompareRequest out;
  out.run_a = request.run_a();
  out.run_b = request.run_b();
  out.channels.assign(request.channels().begin(), request.channels().end());
  if (request.from_s() != 0.0) out.from_s = request.from_s();
  if (request.to_s() != 0.0) out.to_s = request.to_s();
  return out;
}

DecompositionCompareRequest from_proto(const v1::CompareDecompositionsRequest& request) {
  DecompositionCompareRequest out;
  out.batch_a = request.a().batch_id();
  out.group_a = request.a().group_index();
  out.batch_b = request.b().batch_id();
  out.group_b = request.b().group_index();
  out.parts.assign(request.parts().begin(), request.parts().end());
  if (request.from_s() != 0.0) out.from_s = request.from_s();
  if (request.to_s() != 0.0) out.to_s = request.to_s();
  out.include_series = request.include_series();
  out.decimation = request.decimation() == 0 ? 1 : request.decimation();
  return out;
}

void to_proto(const PartComparison& part, v1::PartComparison* out) {
  out->set_part(part.part);
  out->set_channel(part.channel);
  out->set_kind(part.kind);
  to_proto(part.comparison, out->mutable_comparison());
  out->set_start_time_s(part.start_time_s);
  out->set_dt_s(part.dt_s);
  out->mutable_a()->Add(part.a.begin(), part.a.end());
  out->mutable_b()->Add(part.b.begin(), part.b.end());
  out->mutable_difference()->Add(part.difference.begin(), part.difference.end());
}

DeleteRequest from_proto(const v1::DeleteRequest& request) {
  DeleteRequest out;
  out.run_ids.assign(request.run_ids().begin(), request.run_ids().end());
  out.batch_ids.assign(request.batch_ids().begin(), request.batch_ids().end());
  out.dry_run = request.dry_run();
  return out;
}

PruneRequest from_proto(const v1::PruneRequest& request) {
  PruneRequest out;
  if (request.has_older_than_s()) out.older_than_s = request.older_than_s();
  for (int i = 0; i < request.states_size(); ++i) {
    const auto state = from_proto(static_cast<v1::RunState>(request.states(i)));
    if (!state) {
      throw invalid_argument("states[" + std::to_string(i) + "]", std::to_string(request.states(i)),
                             "allowed RUN_STATE_SUCCEEDED, RUN_STATE_FAILED, RUN_STATE_CANCELLED");
    }
    out.states.push_back(*state);
  }
  out.batch_ids.assign(request.batch_ids().begin(), request.batch_ids().end());
  out.dry_run = request.dry_run();
  return out;
}

void to_proto(const DeletionReport& report, v1::DeletionReport* out) {
  out->set_dry_run(report.dry_run);
  out->mutable_batch_ids()->Add(report.batch_ids.begin(), report.batch_ids.end());
  out->mutable_run_ids()->Add(report.run_ids.begin(), report.run_ids.end());
  out->set_decompositions(report.decompositions);
  out->set_sample_bytes(report.sample_bytes);
  out->set_file_bytes_before(report.file_bytes_before);
  out->set_file_bytes_after(report.file_bytes_after);
  for (const auto& kept : report.kept) {
    auto* entry = out->add_kept();
    entry->set_batch_id(kept.batch_id);
    entry->set_reason(kept.reason);
  }
}

void to_proto(const SpectrumOutput& spectrum, v1::Spectrum* out) {
  out->set_channel(spectrum.channel);
  out->set_df_hz(spectrum.df_hz);
  out->set_f0_hz(spectrum.f0_hz);
  out->mutable_amplitude()->Add(spectrum.amplitude.begin(), spectrum.amplitude.end());
  out->set_window(spectrum.window);
  out->set_record_samples(spectrum.record_samples);
}

void to_proto(const SubmitResult& result, v1::SubmitResponse* out) {
  to_proto(result.batch, out->mutable_batch());
  for (const auto& run : result.runs) to_proto(run, out->add_runs());
  out->set_reused_runs(result.reused_runs);
}

void to_proto(const CalibrationRecord& c, v1::Calibration* out) {
  out->set_id(c.id);
  out->set_name(c.name);
  out->set_label(c.label);
  out->set_state(to_proto(c.state));
  out->set_error(c.error);
  out->set_attempts(c.attempts);
  out->set_base_floater(c.base_floater);
  out->set_calibrated_floater(c.calibrated_floater);
  out->set_created_at_unix_ms(c.created_at);
  out->set_started_at_unix_ms(c.started_at.value_or(0));
  out->set_finished_at_unix_ms(c.finished_at.value_or(0));
  out->set_spec_json(c.spec_json);
  if (c.result_json) out->set_result_json(*c.result_json);
  if (c.history_json) out->set_history_json(*c.history_json);
  if (c.floater_json) out->set_floater_json(*c.floater_json);
  if (c.curves_json) out->set_curves_json(*c.curves_json);
  const auto p = nlohmann::json::parse(c.progress_json, nullptr, false);
  if (!p.is_object()) return;
  v1::CalibrationProgress* g = out->mutable_progress();
  auto num = [&](const char* key) {
    const auto it = p.find(key);
    return it != p.end() && it->is_number() ? it->get<double>() : 0.0;
  };
  auto integer = [&](const char* key) {
    const auto it = p.find(key);
    return it != p.end() && it->is_number() ? it->get<std::int64_t>() : std::int64_t{0};
  };
  if (p.contains("stage") && p["stage"].is_string()) g->set_stage(p["stage"].get<std::string>());
  g->set_iteration(static_cast<int>(integer("iteration")));
  g->set_max_iterations(static_cast<int>(integer("max_iterations")));
  g->set_cost(num("cost"));
  g->set_initial_cost(num("initial_cost"));
  g->set_gradient_max_norm(num("gradient_max_norm"));
  g->set_step_norm(num("step_norm"));
  g->set_trust_region_radius(num("trust_region_radius"));
  g->set_step_accepted(p.value("step_accepted", false));
  g->set_engine_runs(integer("engine_runs"));
  g->set_engine_runs_per_iteration(integer("engine_runs_per_iteration"));
  g->set_engine_runs_planned(integer("engine_runs_planned"));
  g->set_elapsed_s(num("elapsed_s"));
  g->set_threads(static_cast<int>(integer("threads")));
  if (p.contains("termination") && p["termination"].is_string())
    g->set_termination(p["termination"].get<std::string>());
}

}  // namespace basintwin::server
