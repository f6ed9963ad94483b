#include "server/core/service.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>

#include "server/core/spec.hpp"
#include "server/common/log.hpp"

namespace basintwin::server {

namespace {

using nlohmann::json;

constexpr int kMaxDecimation = 1000000;
// Values per sweep list; a sweep of three full lists is then at most 64^3 combinations
// before max_runs_per_batch applies.
constexpr std::size_t kMaxSweepValues = 64;
// Version recorded for measured runs (they come from no engine).
constexpr const char* kMeasuredVersion = "measured";

std::string phase_list_text(const std::vector<double>& phases) {
  std::string text = "[";
  for (std::size_t i = 0; i < phases.size(); ++i) {
    text += (i ? ", " : "") + format_number(phases[i]);
  }
  return text + "]";
}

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

// Page tokens: a letter for the list and its order ('r' runs oldest first, 'R' newest
// first; 'b', 'B' for batches) and the last id of the page.
char token_letter(char kind, ListOrder order) {
  return order == ListOrder::kNewestFirst ? static_cast<char>(kind - 'a' + 'A') : kind;
}

std::string encode_token(char kind, ListOrder order, std::int64_t last_id) {
  return std::string(1, token_letter(kind, order)) + std::to_string(last_id);
}

std::int64_t decode_token(const std::string& token, char kind, ListOrder order) {
  if (token.empty()) return 0;
  const bool well_formed =
      token.size() > 1 && token.size() < 20 &&
      (token[0] == kind || token[0] == token_letter(kind, ListOrder::kNewestFirst)) &&
      std::all_of(token.begin() + 1, token.end(), [](char c) { return c >= '0' && c <= '9'; });
  if (!well_formed) {
    throw invalid_argument("page_token", "'" + token.substr(0, 40) + "'",
                           "must be empty or a next_page_token returned by the same list call");
  }
  if (token[0] != token_letter(kind, order)) {
    const bool token_newest = token[0] != kind;
    throw invalid_argument("page_token", "'" + token.substr(0, 40) + "'",
                           std::string("was returned for order ") +
                               (token_newest ? "newest_first" : "oldest_first") +
                               "; ask for the next page in that order, or start again without a "
                               "page_token");
  }
  return std::stoll(token.substr(1));
}

void check_before_id(const std::optional<std::int64_t>& before_id) {
  if (before_id && *before_id <= 0) {
    throw invalid_argument("before_id", std::to_string(*before_id),
                           "must be an id > 0 (only ids below it are listed), or unset");
  }
}

}  // namespace

std::string RunEngine::canonicalize_variant(const std::string& base_spec_json,
                                            const std::vector<SpecEdit>& edits) const {
  json spec = json::parse(base_spec_json);
  for (const auto& edit : edits) {
    spec[json::json_pointer(edit.pointer)] = json::parse(edit.value_json);
  }
  return canonicalize(canonical_json(spec));
}

RunEstimate RunEngine::estimate(const std::string&) const { return {}; }

void validate(const ServiceOptions& options) {
  if (options.work_threads < 1 || options.work_threads > 256) {
    throw std::invalid_argument("work_threads = " + std::to_string(options.work_threads) +
                                " is out of range; allowed 1 to 256");
  }
  const auto& lease = options.lease;
  if (lease.min_ttl.count() < 1 || lease.max_ttl < lease.min_ttl ||
      lease.default_ttl < lease.min_ttl || lease.default_ttl > lease.max_ttl) {
    throw std::invalid_argument(
        "lease.default_ttl = " + std::to_string(lease.default_ttl.count()) +
        " ms must lie in [lease.min_ttl, lease.max_ttl] = [" +
        std::to_string(lease.min_ttl.count()) + ", " + std::to_string(lease.max_ttl.count()) +
        "] ms, with min_ttl >= 1 ms");
  }
  if (lease.max_attempts < 1) {
    throw std::invalid_argument("lease.max_attempts = " + std::to_string(lease.max_attempts) +
                                " must be >= 1");
  }
  if (lease.reap_interval.count() < 1) {
    throw std::invalid_argument("lease.reap_interval = " +
                                std::to_string(lease.reap_interval.count()) + " ms must be > 0");
  }
  if (options.store.chunk_samples < 1) {
    throw std::invalid_argument(
        "store.chunk_samples = " + std::to_string(options.store.chunk_samples) + " must be >= 1");
  }
  if (options.max_queued_runs < 1) {
    throw std::invalid_argument("max_queued_runs = " + std::to_string(options.max_queued_runs) +
                                " must be >= 1");
  }
  if (options.max_run_samples < 1) {
    throw std::invalid_argument("max_run_samples = " + std::to_string(options.max_run_samples) +
                                " must be >= 1");
  }
  if (!(options.max_run_bytes >= 1.0)) {
    throw std::invalid_argument("max_run_bytes = " + format_number(options.max_run_bytes) +
                                " must be >= 1");
  }
  if (options.max_runs_per_batch < 1) {
    throw std::invalid_argument(
        "max_runs_per_batch = " + std::to_string(options.max_runs_per_batch) + " must be >= 1");
  }
  if (options.max_upload_samples < 1) {
    throw std::invalid_argument(
        "max_upload_samples = " + std::to_string(options.max_upload_samples) + " must be >= 1");
  }
  if (options.max_page_size < 1 || options.default_page_size < 1 ||
      options.default_page_size > options.max_page_size) {
    throw std::invalid_argument(
        "default_page_size = " + std::to_string(options.default_page_size) +
        " must be in [1, max_page_size = " + std::to_string(options.max_page_size) + "]");
  }
}

namespace {

RunExecutorFactory required(RunExecutorFactory make_executor) {
  if (!make_executor) {
    throw std::invalid_argument("make_executor: the service core needs a run backend factory");
  }
  return make_executor;
}

}  // namespace

ServiceCore::ServiceCore(const std::filesystem::path& data_dir, RunEngine& engine,
                         PairAnalyzer& analyzer, RunExecutorFactory make_executor,
                         ServiceOptions options, const SeriesAnalyzer* series)
    : engine_(engine),
      analyzer_(analyzer),
      series_(series),
      options_((validate(options), options)),
      store_((std::filesystem::create_directories(data_dir), data_dir), options.store),
      work_pool_(options.work_threads),
      make_executor_(required(std::move(make_executor))) {}

ServiceCore::~ServiceCore() { shutdown(std::chrono::milliseconds(0)); }

void ServiceCore::enqueue(std::int64_t run_id) {
  if (RunExecutor* executor = executor_.load()) executor->enqueue(run_id);
}

void ServiceCore::start() {
  // A PENDING decomposition was being computed when the process died (its parts and summary
  // are written in one transaction with its completion, so nothing of it is stored): drop
  // the claim and compute it again, with every group that completed without one.
  const int discarded = store_.discard_pending_decompositions();
  if (discarded > 0) {
    log_line("core", std::to_string(discarded) + " interrupted decomposition(s) recomputed");
  }
  // Workers could not renew while this server was down: their leases get their TTL again
  // rather than expiring at once.
  const int renewed = store_.renew_all_leases();
  if (renewed > 0) {
    log_line("core", std::to_string(renewed) +
                         " run(s) RUNNING under a worker lease keep it (TTL renewed from now)");
  }
  work_pool_.start();
  executor_owner_ =
      make_executor_(store_, engine_, [this](std::int64_t run_id) { on_run_changed(run_id); });
  // Published before recover(): a submission that stored its runs before recover() scans the
  // store is found by the scan, one that stores them after is enqueued by its own call.
  executor_ = executor_owner_.get();
  executor_owner_->recover();
  reaper_ = std::thread([this] { reaper_loop(); });
  for (std::int64_t after = 0;;) {
    const auto batches = store_.list_batches({.state = RunState::kRunning}, after, 200);
    if (batches.empty()) break;
    for (const auto& batch : batches) {
      after = batch.id;
      if (batch.kind == BatchKind::kSingle) continue;
      for (int group = 0; group < batch.group_count; ++group) {
        schedule_decomposition(batch.id, group);
      }
    }
  }
}

void ServiceCore::shutdown(std::chrono::milliseconds grace) {
  {
    std::lock_guard lock(reaper_mutex_);
    reaper_stop_ = true;
  }
  reaper_wake_.notify_all();
  if (reaper_.joinable()) reaper_.join();
  if (executor_owner_) executor_owner_->shutdown(grace);
  work_pool_.shutdown();
}

void ServiceCore::reaper_loop() {
  std::unique_lock lock(reaper_mutex_);
  while (!reaper_stop_) {
    reaper_wake_.wait_for(lock, options_.lease.reap_interval, [this] { return reaper_stop_; });
    if (reaper_stop_) break;
    lock.unlock();
    try {
      reap_expired_leases();
    } catch (const std::exception& e) {
      log_line("core", std::string("lease reaper: ") + e.what());
    }
    lock.lock();
  }
}

int ServiceCore::reap_expired_leases() {
  const auto expired = store_.expire_leases(now_ms(), options_.lease.max_attempts);
  for (const auto& lease : expired) {
    log_line("core", "run " + std::to_string(lease.run_id) + ": the lease of " +
                         (lease.worker.empty() ? std::string("its worker") : lease.worker) +
                         " expired (attempt " + std::to_string(lease.attempts) + " of " +
                         std::to_string(options_.lease.max_attempts) + "); " +
                         (lease.requeued ? "queued again" : "FAILED"));
    on_run_changed(lease.run_id);
    if (lease.requeued) enqueue(lease.run_id);
  }
  return static_cast<int>(expired.size());
}

namespace {

ServiceError lease_error(const LeaseReply& reply) {
  switch (reply.status) {
    case LeaseStatus::kRejected:
      return ServiceError(ErrorCode::kFailedPrecondition, reply.reason);
    case LeaseStatus::kCancelled:
      return ServiceError(ErrorCode::kFailedPrecondition,
                          "lease_id: " + reply.reason + "; nothing more is stored for it",
                          "lease_id");
    default:
      return ServiceError(ErrorCode::kFailedPrecondition, "lease_id: " + reply.reason,
                          "lease_id");
  }
}

}  // namespace

std::optional<WorkerLease> ServiceCore::lease_run(std::optional<std::int64_t> run_id,
                                                  const std::string& worker,
                                                  std::optional<std::chrono::milliseconds> ttl) {
  const auto& limits = options_.lease;
  const auto granted = ttl.value_or(limits.default_ttl);
  if (granted < limits.min_ttl || granted > limits.max_ttl) {
    throw invalid_argument("lease_ttl_s", format_number(static_cast<double>(granted.count()) / 1e3),
                           "must be in [" +
                               format_number(static_cast<double>(limits.min_ttl.count()) / 1e3) +
                               ", " +
                               format_number(static_cast<double>(limits.max_ttl.count()) / 1e3) +
                               "] s, or 0 for the server's default of " +
                               format_number(static_cast<double>(limits.default_ttl.count()) / 1e3));
  }
  if (run_id && *run_id <= 0) {
    throw invalid_argument("run_id", std::to_string(*run_id), "must be > 0, or 0 for any run");
  }
  const LeaseOffer offer = store_.lease_run(run_id, worker, granted);
  switch (offer.status) {
    case LeaseOffer::Status::kNothingQueued:
      return std::nullopt;
    case LeaseOffer::Status::kNoSuchRun:
      throw not_found("run", *run_id);
    case LeaseOffer::Status::kNotQueued:
      throw ServiceError(ErrorCode::kFailedPrecondition,
                         "run_id = " + std::to_string(*run_id) + ": the run is " +
                             std::string(to_string(offer.state)) +
                             "; only a QUEUED run can be leased",
                         "run_id");
    case LeaseOffer::Status::kLeased:
      break;
  }
  on_run_changed(offer.grant.run.id);
  return WorkerLease{offer.grant.run, offer.grant.lease_id, granted, offer.grant.expires_at};
}

LeaseState ServiceCore::renew_lease(std::int64_t run_id, const std::string& lease_id,
                                    std::optional<double> progress) {
  const LeaseReply reply = store_.renew_lease(run_id, lease_id, progress);
  if (reply.status == LeaseStatus::kCancelled) return LeaseState{true, 0};
  if (reply.status != LeaseStatus::kHeld) throw lease_error(reply);
  if (progress) on_run_changed(run_id);
  return LeaseState{false, reply.expires_at};
}

void ServiceCore::stage_channels(std::int64_t run_id, const std::string& lease_id,
                                 const std::vector<Channel>& channels) {
  std::set<std::string> names;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const Channel& channel = channels[c];
    const std::string field = "channels[" + std::to_string(c) + "]";
    if (channel.name.empty()) throw invalid_argument(field + ".channel", "''", "must not be empty");
    if (!names.insert(channel.name).second) {
      throw invalid_argument(field + ".channel", "'" + channel.name + "'", "appears twice");
    }
    if (!(channel.dt > 0.0) || !std::isfinite(channel.dt)) {
      throw invalid_argument(field + ".dt_s", format_number(channel.dt), "must be finite and > 0 s");
    }
    if (!std::isfinite(channel.start_time)) {
      throw invalid_argument(field + ".start_time_s", format_number(channel.start_time),
                             "must be finite");
    }
  }
  const LeaseReply reply =
      store_.stage_channels(run_id, lease_id, channels, options_.max_upload_samples);
  if (reply.status == LeaseStatus::kRejected) throw too_large(reply.reason);
  if (reply.status != LeaseStatus::kHeld) throw lease_error(reply);
}

RunRecord ServiceCore::complete_leased(std::int64_t run_id, const std::string& lease_id,
                                       const std::vector<std::string>& channel_names,
                                       const std::string& engine_version) {
  const LeaseReply reply = store_.complete_leased(run_id, lease_id, channel_names, engine_version);
  if (reply.status != LeaseStatus::kHeld) throw lease_error(reply);
  on_run_changed(run_id);
  return get_run(run_id);
}

RunRecord ServiceCore::fail_leased(std::int64_t run_id, const std::string& lease_id,
                                   const std::string& error, bool give_back) {
  if (!give_back && error.empty()) {
    throw invalid_argument("error", "''", "a failed run needs the reason it failed");
  }
  const LeaseReply reply = store_.fail_leased(run_id, lease_id, error, give_back,
                                               options_.lease.max_attempts);
  if (reply.status != LeaseStatus::kHeld) throw lease_error(reply);
  on_run_changed(run_id);
  RunRecord run = get_run(run_id);
  if (run.state == RunState::kQueued) enqueue(run_id);
  return run;
}

NewRun ServiceCore::prepare_run(const json& spec, int group_index, const std::string& case_name,
                                std::string_view field) {
  NewRun run;
  run.group_index = group_index;
  run.case_name = case_name;
  run.phase_deg = phase_of(spec);
  return finish_run(
      std::move(run),
      [&] { return engine_.canonicalize(canonical_json(with_named_floater(spec))); }, field);
}

json ServiceCore::with_named_floater(const json& spec) const {
  if (!floater_lookup_ || !spec.is_object()) return spec;
  const auto it = spec.find("floater");
  if (it == spec.end() || !it->is_string()) return spec;
  const auto definition = floater_lookup_(it->get<std::string>());
  if (!definition) return spec;
  json out = spec;
  out["floater"] = json::parse(*definition);
  return out;
}

NewRun ServiceCore::prepare_variant(const json& base, const std::vector<SpecEdit>& edits,
                                    double phase_deg, int group_index,
                                    const std::string& case_name, std::string_view field) {
  NewRun run;
  run.group_index = group_index;
  run.case_name = case_name;
  run.phase_deg = phase_deg;
  return finish_run(
      std::move(run),
      [&] { return engine_.canonicalize_variant(canonical_json(with_named_floater(base)), edits); },
      field);
}

NewRun ServiceCore::finish_run(NewRun run, const std::function<std::string()>& canonicalize,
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

void ServiceCore::admit(const std::string& canonical_spec, std::string_view field) const {
  RunEstimate cost;
  try {
    cost = engine_.estimate(canonical_spec);
  } catch (const std::exception& e) {
    throw ServiceError(ErrorCode::kInvalidArgument,
                       std::string(field) + ": the engine cannot estimate the run: " + e.what());
  }
  if (cost.samples > options_.max_run_samples) {
    throw ServiceError(
        ErrorCode::kInvalidArgument,
        std::string(field) + ": " + cost.samples_field + ": the run would record " +
            std::to_string(cost.samples) + " samples (" + cost.samples_detail +
            "), more than this server's limit of " + std::to_string(options_.max_run_samples) +
            " (serve --max-run-samples); its CPU time would be about " +
            format_number(std::round(cost.seconds)) + " s",
        cost.samples_field);
  }
  if (cost.bytes > options_.max_run_bytes) {
    throw ServiceError(ErrorCode::kInvalidArgument,
                       std::string(field) + ": " + cost.bytes_field + ": the run would need about " +
                           format_number(cost.bytes / 1e6) + " MB (" + cost.bytes_detail +
                           "), more than this server's limit of " +
                           format_number(options_.max_run_bytes / 1e6) +
                           " MB (serve --max-run-bytes); its CPU time would be about " +
                           format_number(std::round(cost.seconds)) + " s",
                       cost.bytes_field);
  }
}

SubmitResult ServiceCore::submit(const NewBatch& batch, std::vector<NewRun> runs, bool fresh) {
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
  SubmitResult result;
  result.batch = *created;
  result.reused_runs = reused;
  // Watchers of everything see the new records before any worker changes them.
  for (const auto id : created->run_ids) publish_run(id);
  if (hub_.has_batch_watchers(created->id)) publish_batch(created->id);
  for (const auto id : created->run_ids) {
    auto run = store_.get_run(id);
    if (!run) continue;
    log_state(*run);
    if (run->state == RunState::kQueued) enqueue(id);
    result.runs.push_back(std::move(*run));
  }
  if (created->kind != BatchKind::kSingle) {
    for (int group = 0; group < created->group_count; ++group) {
      schedule_decomposition(created->id, group);
    }
  }
  return result;
}

SubmitResult ServiceCore::submit_run(const SubmitRunRequest& request) {
  json spec = parse_spec(request.spec_json, "spec_json");
  // An absent phase is crest-focused; writing it out makes both the same canonical spec
  // (and the same as the crest twin of a pair).
  apply_phase(spec, phase_of(spec));
  NewBatch batch;
  batch.kind = BatchKind::kSingle;
  batch.phases_deg = {phase_of(spec)};
  batch.group_count = 1;
  batch.label = request.label.empty() ? case_name_of(spec) : request.label;
  batch.request_json = json{{"kind", "single"}, {"spec", spec}, {"fresh", request.fresh}}.dump();
  return submit(batch, {prepare_run(spec, 0, case_name_of(spec), "spec_json")}, request.fresh);
}

SubmitResult ServiceCore::submit_pair(const SubmitPairRequest& request) {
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
    json spec = parse_spec(request.base_specs_json[g], field);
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
  return submit(batch, std::move(runs), request.fresh);
}

SubmitResult ServiceCore::submit_sweep(const SubmitSweepRequest& request) {
  const json base = parse_spec(request.base_spec_json, "base_spec_json");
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
  return submit(batch, std::move(runs), request.fresh);
}

RunRecord ServiceCore::get_run(std::int64_t run_id) {
  auto run = store_.get_run(run_id);
  if (!run) throw not_found("run", run_id);
  return std::move(*run);
}

BatchRecord ServiceCore::get_batch(std::int64_t batch_id) {
  auto batch = store_.get_batch(batch_id);
  if (!batch) throw not_found("batch", batch_id);
  return std::move(*batch);
}

int ServiceCore::page_size(int requested) const {
  if (requested == 0) return options_.default_page_size;
  if (requested < 0 || requested > options_.max_page_size) {
    throw invalid_argument("page_size", std::to_string(requested),
                           "must be in [1, " + std::to_string(options_.max_page_size) +
                               "], or 0 for the default of " +
                               std::to_string(options_.default_page_size));
  }
  return requested;
}

RunPage ServiceCore::list_runs(const ListRunsRequest& request) {
  const int size = page_size(request.page_size);
  const std::int64_t past = decode_token(request.page_token, 'r', request.order);
  check_before_id(request.filter.before_id);
  if (request.filter.batch_id && !store_.get_batch(*request.filter.batch_id)) {
    // An empty list would read as "the batch has no runs"; a batch always has some.
    throw ServiceError(ErrorCode::kNotFound,
                       "batch_id = " + std::to_string(*request.filter.batch_id) +
                           ": no batch with that id",
                       "batch_id");
  }
  RunPage page;
  page.runs = store_.list_runs(request.filter, past, size + 1, request.order);
  if (static_cast<int>(page.runs.size()) > size) {
    page.runs.resize(size);
    page.next_page_token = encode_token('r', request.order, page.runs.back().id);
  }
  return page;
}

BatchPage ServiceCore::list_batches(const ListBatchesRequest& request) {
  const int size = page_size(request.page_size);
  const std::int64_t past = decode_token(request.page_token, 'b', request.order);
  check_before_id(request.filter.before_id);
  BatchPage page;
  page.batches = store_.list_batches(request.filter, past, size + 1, request.order);
  if (static_cast<int>(page.batches.size()) > size) {
    page.batches.resize(size);
    page.next_page_token = encode_token('b', request.order, page.batches.back().id);
  }
  return page;
}

RunRecord ServiceCore::cancel_run(std::int64_t run_id) {
  const RunRecord run = get_run(run_id);
  if (is_terminal(run.state)) {
    throw failed_precondition("run " + std::to_string(run_id) + " is " +
                              std::string(to_string(run.state)) +
                              "; only QUEUED or RUNNING runs can be cancelled");
  }
  // The store transition is what counts (the worker's later writes need RUNNING); the
  // executor flag stops the engine early.
  // When the run ended meanwhile, its backend has published (and logged) that end.
  if (store_.cancel_run(run_id)) {
    if (RunExecutor* executor = executor_.load()) executor->request_cancel(run_id);
    on_run_changed(run_id);
  }
  return get_run(run_id);
}

BatchRecord ServiceCore::cancel_batch(std::int64_t batch_id) {
  const BatchRecord batch = get_batch(batch_id);
  int cancelled = 0;
  for (const auto id : batch.run_ids) {
    if (store_.cancel_run(id)) {
      if (RunExecutor* executor = executor_.load()) executor->request_cancel(id);
      on_run_changed(id);
      ++cancelled;
    }
  }
  if (cancelled == 0) {
    throw failed_precondition("batch " + std::to_string(batch_id) + " is " +
                              std::string(to_string(batch.state)) +
                              " and has no QUEUED or RUNNING run to cancel");
  }
  return get_batch(batch_id);
}

Subscription ServiceCore::watch_run(std::int64_t run_id, WatchHub::RunCallback callback) {
  std::lock_guard lock(publish_mutex_);
  const RunRecord current = get_run(run_id);
  callback(current);
  return hub_.subscribe_run(run_id, std::move(callback));
}

Subscription ServiceCore::watch_batch(std::int64_t batch_id, WatchHub::BatchCallback callback) {
  std::lock_guard lock(publish_mutex_);
  const BatchRecord current = get_batch(batch_id);
  callback(current);
  return hub_.subscribe_batch(batch_id, std::move(callback));
}

Subscription ServiceCore::watch_all(WatchHub::RunCallback on_run,
                                    WatchHub::BatchCallback on_batch) {
  return hub_.subscribe_all(std::move(on_run), std::move(on_batch));
}

void ServiceCore::publish_run(std::int64_t run_id) {
  std::lock_guard lock(publish_mutex_);
  if (!hub_.has_run_watchers(run_id)) return;
  if (const auto run = store_.get_run(run_id)) hub_.publish(*run);
}

void ServiceCore::on_run_changed(std::int64_t run_id) {
  std::optional<RunRecord> run;
  {
    std::lock_guard lock(publish_mutex_);
    run = store_.get_run(run_id);
    if (!run) return;
    log_state(*run);
    hub_.publish(*run);
    if (hub_.has_batch_watchers(run->batch_id)) publish_batch(run->batch_id);
  }
  // On the pool, so neither a request thread (uploads) nor a run's worker waits for it.
  if (run->state == RunState::kSucceeded) schedule_decomposition(run->batch_id, run->group_index);
}

void ServiceCore::log_state(const RunRecord& run) {
  std::lock_guard lock(state_log_mutex_);
  const auto it = logged_states_.find(run.id);
  const bool known = it != logged_states_.end();
  if (known && it->second == run.state) return;
  std::string line = "run " + std::to_string(run.id) + " (" + run.case_name + ", phase " +
                     format_number(run.phase_deg) + ", batch " + std::to_string(run.batch_id) +
                     (run.group_index > 0 ? ", group " + std::to_string(run.group_index) : "") +
                     ") " + std::string(to_string(run.state));
  switch (run.state) {
    case RunState::kQueued:
      if (known && it->second == RunState::kRunning) line += " again";
      break;
    case RunState::kRunning:
      if (!run.lease_id.empty()) line += " on " + run.lease_worker;
      if (run.attempts > 1) line += ", attempt " + std::to_string(run.attempts);
      break;
    case RunState::kSucceeded:
      if (run.reused_from) {
        line += ": the result of run " + std::to_string(*run.reused_from) + " reused";
      } else if (run.source == RunSource::kMeasured) {
        line += ": measured, uploaded";
      } else if (run.started_at && run.finished_at) {
        line += " in " +
                format_number(static_cast<double>(*run.finished_at - *run.started_at) / 1000.0) +
                " s";
      }
      break;
    case RunState::kFailed:
      line += ": " + run.error;
      break;
    case RunState::kCancelled:
      break;
  }
  log_line("core", line);
  if (is_terminal(run.state)) {
    if (known) logged_states_.erase(it);
  } else if (known) {
    it->second = run.state;
  } else {
    logged_states_.emplace(run.id, run.state);
  }
}

void ServiceCore::publish_batch(std::int64_t batch_id) {
  std::lock_guard lock(publish_mutex_);
  if (const auto batch = store_.get_batch(batch_id)) hub_.publish(*batch);
}

void ServiceCore::schedule_decomposition(std::int64_t batch_id, int group_index) {
  work_pool_.post([this, batch_id, group_index] { maybe_decompose(batch_id, group_index); });
}

void ServiceCore::maybe_decompose(std::int64_t batch_id, int group_index) {
  const auto batch = store_.get_batch(batch_id);
  if (!batch || batch->kind == BatchKind::kSingle) return;
  std::vector<RunRecord> members;
  for (auto& run : store_.group_runs(batch_id, group_index)) {
    if (run.state == RunState::kSucceeded) members.push_back(std::move(run));
  }
  std::vector<double> phases;
  for (const auto& run : members) phases.push_back(run.phase_deg);
  if (phases != batch->phases_deg) return;  // not complete (yet)
  std::vector<std::int64_t> ids;
  for (const auto& run : members) ids.push_back(run.id);
  // Exactly one caller wins the claim; the others see the group as taken.
  if (!store_.claim_decomposition(batch_id, group_index, ids, phases)) return;

  const std::string where =
      "batch " + std::to_string(batch_id) + " group " + std::to_string(group_index);
  try {
    using Clock = std::chrono::steady_clock;
    const auto ms_since = [](Clock::time_point from) {
      return std::to_string(
          std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - from).count());
    };
    const auto read_start = Clock::now();
    std::vector<PhaseMember> inputs;
    for (const auto& run : members) {
      PhaseMember member{run.id, run.phase_deg, run.source, run.spec_json, {}};
      const ChannelOwner owner{ChannelOwnerKind::kRun, run.reused_from.value_or(run.id)};
      for (const auto& info : store_.list_channels(owner)) {
        if (auto channel = store_.read_channel(owner, info.name)) {
          member.channels.push_back(std::move(*channel));
        }
      }
      inputs.push_back(std::move(member));
    }
    const std::string read_ms = ms_since(read_start);
    const auto analysis_start = Clock::now();
    DecompositionOutput output = analyzer_.analyze(inputs);
    const std::string analysis_ms = ms_since(analysis_start);
    const auto store_start = Clock::now();
    store_.complete_decomposition(batch_id, group_index, output.parts, output.summary_json,
                                  analyzer_.version());
    log_line("core", "decomposed " + where + " (" + std::to_string(output.parts.size()) +
                         " parts; members read in " + read_ms + " ms, analysed in " +
                         analysis_ms + " ms, stored in " + ms_since(store_start) + " ms)");
  } catch (const std::exception& e) {
    log_line("core", "decomposition of " + where + " FAILED: " + e.what());
    store_.fail_decomposition(batch_id, group_index, e.what());
  }
  publish_batch(batch_id);
}

std::vector<ChannelInfo> ServiceCore::run_channels(std::int64_t run_id) {
  const RunRecord run = get_run(run_id);
  if (run.state != RunState::kSucceeded) {
    throw failed_precondition("run " + std::to_string(run_id) + " is " +
                              std::string(to_string(run.state)) +
                              "; its channels exist once it has SUCCEEDED");
  }
  return store_.list_channels({ChannelOwnerKind::kRun, run.reused_from.value_or(run.id)});
}

Channel ServiceCore::read_run_channel(std::int64_t run_id, const std::string& name,
                                      const ChannelWindow& window) {
  const RunRecord run = get_run(run_id);
  if (run.state != RunState::kSucceeded) {
    throw failed_precondition("run " + std::to_string(run_id) + " is " +
                              std::string(to_string(run.state)) +
                              "; its channels exist once it has SUCCEEDED");
  }
  return read_window({ChannelOwnerKind::kRun, run.reused_from.value_or(run.id)}, name, window,
                     "run " + std::to_string(run_id));
}

Channel ServiceCore::read_window(ChannelOwner owner, const std::string& name,
                                 const ChannelWindow& window, const std::string& what) {
  if (window.decimation < 1 || window.decimation > kMaxDecimation) {
    throw invalid_argument("decimation", std::to_string(window.decimation),
                           "must be in [1, " + std::to_string(kMaxDecimation) + "]");
  }
  for (const auto& [field, value] :
       {std::pair{"start_time", window.start_time}, std::pair{"end_time", window.end_time}}) {
    if (value && !std::isfinite(*value)) {
      throw invalid_argument(field, format_number(*value), "must be a finite time [s]");
    }
  }
  if (window.start_time && window.end_time && *window.end_time < *window.start_time) {
    throw invalid_argument("end_time", format_number(*window.end_time),
                           "must be >= start_time = " + format_number(*window.start_time));
  }
  const auto info = store_.find_channel(owner, name);
  if (!info) {
    std::string known;
    for (const auto& channel : store_.list_channels(owner)) {
      known += (known.empty() ? "" : ", ") + channel.name;
    }
    throw ServiceError(ErrorCode::kNotFound, "channel = '" + name + "': " + what +
                                                 " has no such channel; it has " +
                                                 (known.empty() ? "none" : known));
  }
  std::int64_t first = 0;
  std::int64_t last = info->sample_count - 1;  // inclusive
  if (window.start_time) {
    first = std::max<std::int64_t>(
        0, static_cast<std::int64_t>(
               std::ceil((*window.start_time - info->start_time) / info->dt - 1e-9)));
  }
  if (window.end_time) {
    last = std::min<std::int64_t>(
        last, static_cast<std::int64_t>(
                  std::floor((*window.end_time - info->start_time) / info->dt + 1e-9)));
  }
  Channel channel{info->name,
                  info->start_time + static_cast<double>(first) * info->dt,
                  info->dt * window.decimation,
                  {}};
  if (last < first && info->sample_count > 0) {
    // A window that holds no sample is a request error, not an empty answer: a script
    // would otherwise write a header-only CSV and carry on.
    const double record_end =
        info->start_time + static_cast<double>(info->sample_count - 1) * info->dt;
    const bool starts_after_end = window.start_time && *window.start_time > record_end;
    throw invalid_argument(
        starts_after_end ? "start_time" : "end_time",
        format_number(starts_after_end ? *window.start_time : window.end_time.value_or(0.0)),
        "the window [" + (window.start_time ? format_number(*window.start_time) : "start") +
            ", " + (window.end_time ? format_number(*window.end_time) : "end") +
            "] s holds no sample of " + what + "'s " + name + ", which has samples from " +
            format_number(info->start_time) + " to " + format_number(record_end) +
            " s every " + format_number(info->dt) + " s");
  }
  if (last < first) return channel;
  if (window.decimation == 1 && !window.start_time && !window.end_time) {
    return *store_.read_channel(owner, name);  // checksum verified
  }
  const auto samples = store_.read_samples(info->id, first, last - first + 1);
  for (std::size_t i = 0; i < samples.size(); i += static_cast<std::size_t>(window.decimation)) {
    channel.values.push_back(samples[i]);
  }
  return channel;
}

DecompositionRecord ServiceCore::get_decomposition(std::int64_t batch_id, int group_index) {
  const DecompositionRecord record = decomposition_record(batch_id, group_index);
  if (record.state == DecompositionState::kFailed) {
    throw failed_precondition("the decomposition of batch " + std::to_string(batch_id) + " group " +
                              std::to_string(group_index) + " failed: " + record.error);
  }
  return record;
}

DecompositionRecord ServiceCore::decomposition_record(std::int64_t batch_id, int group_index) {
  const BatchRecord batch = get_batch(batch_id);
  if (batch.kind == BatchKind::kSingle) {
    throw failed_precondition("batch " + std::to_string(batch_id) +
                              " is a single run; only pair, four_phase and sweep batches have "
                              "decompositions");
  }
  if (group_index < 0 || group_index >= batch.group_count) {
    throw invalid_argument("group_index", std::to_string(group_index),
                           "batch " + std::to_string(batch_id) + " has groups 0 to " +
                               std::to_string(batch.group_count - 1));
  }
  const auto record = store_.get_decomposition(batch_id, group_index);
  if (record && (record->state == DecompositionState::kSucceeded ||
                 record->state == DecompositionState::kFailed)) {
    return *record;
  }
  std::string members;
  const auto runs = store_.group_runs(batch_id, group_index);
  for (const auto& run : runs) {
    members += (members.empty() ? "" : ", ") + std::string("run ") + std::to_string(run.id) +
               " (phase " + format_number(run.phase_deg) + ") is " +
               std::string(to_string(run.state));
  }
  if (runs.size() < batch.phases_deg.size()) {
    members += (members.empty() ? "" : ", ") +
               std::to_string(batch.phases_deg.size() - runs.size()) +
               " member(s) not uploaded yet";
  }
  throw failed_precondition("batch " + std::to_string(batch_id) + " group " +
                            std::to_string(group_index) + " is incomplete: " + members +
                            (record ? "; the decomposition is being computed" : ""));
}

std::vector<ChannelInfo> ServiceCore::decomposition_parts(std::int64_t batch_id, int group_index) {
  const auto record = get_decomposition(batch_id, group_index);
  return store_.list_channels({ChannelOwnerKind::kDecomposition, record.id});
}

Channel ServiceCore::read_decomposition_part(std::int64_t batch_id, int group_index,
                                             const std::string& name, const ChannelWindow& window) {
  const auto record = get_decomposition(batch_id, group_index);
  return read_window({ChannelOwnerKind::kDecomposition, record.id}, name, window,
                     "the decomposition of batch " + std::to_string(batch_id) + " group " +
                         std::to_string(group_index));
}

std::vector<SpectrumOutput> ServiceCore::spectra(const SpectraRequest& request) {
  if ((request.run_id > 0) == (request.batch_id > 0)) {
    throw invalid_argument("run_id, batch_id",
                           std::to_string(request.run_id) + ", " + std::to_string(request.batch_id),
                           "give exactly one: run_id for a run's channels, batch_id (with "
                           "group_index) for a decomposition's parts");
  }
  if (request.run_id < 0 || request.batch_id < 0) {
    throw invalid_argument(request.run_id < 0 ? "run_id" : "batch_id",
                           std::to_string(std::min(request.run_id, request.batch_id)),
                           "ids are > 0");
  }
  if (!(request.max_frequency_hz >= 0.0) || !std::isfinite(request.max_frequency_hz)) {
    throw invalid_argument("max_frequency_hz", format_number(request.max_frequency_hz),
                           "must be a finite frequency >= 0 Hz (0: up to Nyquist)");
  }
  // The owner of the channels and what to call it in messages; the checks of the record
  // (SUCCEEDED run, complete group) come from the same calls as series reads.
  ChannelOwner owner;
  std::string what;
  std::vector<ChannelInfo> stored;
  if (request.run_id > 0) {
    stored = run_channels(request.run_id);
    const RunRecord run = get_run(request.run_id);
    owner = {ChannelOwnerKind::kRun, run.reused_from.value_or(run.id)};
    what = "run " + std::to_string(request.run_id);
  } else {
    const DecompositionRecord record = get_decomposition(request.batch_id, request.group_index);
    owner = {ChannelOwnerKind::kDecomposition, record.id};
    stored = store_.list_channels(owner);
    what = "the decomposition of batch " + std::to_string(request.batch_id) + " group " +
           std::to_string(request.group_index);
  }
  std::vector<ChannelInfo> selected;
  if (request.channels.empty()) {
    selected = stored;
  } else {
    for (const auto& name : request.channels) {
      const auto it = std::find_if(stored.begin(), stored.end(),
                                   [&](const ChannelInfo& info) { return info.name == name; });
      if (it == stored.end()) {
        std::string known;
        for (const auto& info : stored) known += (known.empty() ? "" : ", ") + info.name;
        throw ServiceError(ErrorCode::kNotFound,
                           "channel = '" + name + "': " + what + " has no such channel; it has " +
                               (known.empty() ? "none" : known),
                           "channels");
      }
      selected.push_back(*it);
    }
  }
  if (series_ == nullptr) throw internal_error("this server has no series analyzer");
  // Bins per channel before reading anything: k = 0 .. floor(fmax / df), capped by Nyquist.
  std::int64_t total_bins = 0;
  double tightest_fmax = std::numeric_limits<double>::infinity();
  for (const auto& info : selected) {
    const std::int64_t n = series_->spectrum_samples(info.sample_count);
    const std::int64_t nyquist_bins = n / 2 + 1;
    const double df = 1.0 / (static_cast<double>(n) * info.dt);
    std::int64_t bins = nyquist_bins;
    if (request.max_frequency_hz > 0.0) {
      bins = std::min<std::int64_t>(
          nyquist_bins,
          static_cast<std::int64_t>(std::floor(request.max_frequency_hz / df + 1e-9)) + 1);
    }
    if (bins > kMaxSpectrumBins) {
      tightest_fmax = std::min(tightest_fmax, static_cast<double>(kMaxSpectrumBins - 1) * df);
      throw invalid_argument(
          "max_frequency_hz", format_number(request.max_frequency_hz),
          "channel " + info.name + " of " + what + " would have " + std::to_string(bins) +
              " bins (df = " + format_number(df) + " Hz); at most " +
              std::to_string(kMaxSpectrumBins) +
              " per spectrum: ask for max_frequency_hz <= " + format_number(tightest_fmax));
    }
    total_bins += bins;
  }
  if (total_bins > kMaxSpectraBins) {
    throw invalid_argument("channels", std::to_string(selected.size()) + " channels",
                           "their spectra would have " + std::to_string(total_bins) +
                               " bins; at most " + std::to_string(kMaxSpectraBins) +
                               " per request: name fewer channels or lower max_frequency_hz");
  }
  std::vector<SpectrumOutput> out;
  for (const auto& info : selected) {
    const auto channel = store_.read_channel(owner, info.name);  // checksum verified
    if (!channel) throw internal_error("channel " + info.name + " of " + what + " vanished");
    try {
      out.push_back(series_->spectrum(*channel, request.max_frequency_hz));
    } catch (const std::invalid_argument& e) {
      throw failed_precondition("the spectrum of channel " + info.name + " of " + what +
                                " cannot be computed: " + e.what());
    }
  }
  return out;
}

namespace {

std::string span_text(const Channel& channel) {
  const double end =
      channel.start_time +
      static_cast<double>(channel.values.empty() ? 0 : channel.values.size() - 1) * channel.dt;
  return "[" + format_number(channel.start_time) + ", " + format_number(end) + "] s";
}

double last_time(const Channel& channel) {
  return channel.start_time + static_cast<double>(channel.values.size() - 1) * channel.dt;
}

// Value of `channel` at time t within its span, linear between samples; a t on a sample
// (to 1e-9 of a step) takes that sample exactly, so equal grids compare sample for sample.
double interpolate(const Channel& channel, double t) {
  const double position = (t - channel.start_time) / channel.dt;
  const auto last = static_cast<std::int64_t>(channel.values.size()) - 1;
  const auto nearest = static_cast<std::int64_t>(std::llround(position));
  if (std::abs(position - static_cast<double>(nearest)) < 1e-9 && nearest >= 0 && nearest <= last) {
    return channel.values[static_cast<std::size_t>(nearest)];
  }
  const auto below = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(position)), 0,
                                              std::max<std::int64_t>(last - 1, 0));
  const double fraction = position - static_cast<double>(below);
  const double a = channel.values[static_cast<std::size_t>(below)];
  const double b = channel.values[static_cast<std::size_t>(std::min(below + 1, last))];
  return a + (b - a) * fraction;
}

}  // namespace

ComparedSeries ServiceCore::compare_channel(const Channel& a, const Channel& b,
                                            const std::string& name, const std::string& a_name,
                                            const std::string& b_name,
                                            const std::optional<double>& from_s,
                                            const std::optional<double>& to_s,
                                            bool keep_series) const {
  if (a.values.size() < 2 || b.values.size() < 2) {
    throw failed_precondition("channel " + name + ": " + (a.values.size() < 2 ? a_name : b_name) +
                              " has fewer than 2 samples; nothing to compare");
  }
  double from = std::max(a.start_time, b.start_time);
  double to = std::min(last_time(a), last_time(b));
  if (from_s) from = std::max(from, *from_s);
  if (to_s) to = std::min(to, *to_s);
  // a's samples in [from, to].
  const auto first = static_cast<std::int64_t>(std::ceil((from - a.start_time) / a.dt - 1e-9));
  const auto last = std::min<std::int64_t>(
      static_cast<std::int64_t>(a.values.size()) - 1,
      static_cast<std::int64_t>(std::floor((to - a.start_time) / a.dt + 1e-9)));
  if (to < from || last - first + 1 < 2) {
    const std::string window =
        from_s || to_s
            ? " within the window [" + (from_s ? format_number(*from_s) : std::string("-inf")) +
                  ", " + (to_s ? format_number(*to_s) : std::string("inf")) + "] s"
            : "";
    throw failed_precondition("channel " + name + ": " + a_name + " spans " + span_text(a) +
                              " and " + b_name + " spans " + span_text(b) +
                              "; they share no time span (of 2 samples or more)" + window);
  }
  ComparedSeries out;
  out.reference.reserve(static_cast<std::size_t>(last - first + 1));
  out.other.reserve(out.reference.capacity());
  for (std::int64_t i = first; i <= last; ++i) {
    const double t = a.start_time + static_cast<double>(i) * a.dt;
    out.reference.push_back(a.values[static_cast<std::size_t>(i)]);
    out.other.push_back(interpolate(b, std::clamp(t, b.start_time, last_time(b))));
  }
  ChannelComparison& comparison = out.comparison;
  comparison.channel = name;
  comparison.samples = last - first + 1;
  comparison.start_time_s = a.start_time + static_cast<double>(first) * a.dt;
  comparison.end_time_s = a.start_time + static_cast<double>(last) * a.dt;
  out.dt = a.dt;
  try {
    comparison.metrics = series_->compare(out.other, out.reference, a.dt);
  } catch (const std::invalid_argument& e) {
    throw failed_precondition("channel " + name + " of " + b_name + " against " + a_name +
                              " cannot be compared: " + e.what());
  }
  comparison.unit = series_->unit(name);
  if (!keep_series) {
    out.reference = {};
    out.other = {};
  }
  return out;
}

namespace {

// The span both comparisons (of runs, of decompositions) take: optional finite times, to_s
// after from_s.
void check_compare_span(const std::optional<double>& from_s, const std::optional<double>& to_s) {
  for (const auto& [field, value] : {std::pair{"from_s", from_s}, std::pair{"to_s", to_s}}) {
    if (value && !std::isfinite(*value)) {
      throw invalid_argument(field, format_number(*value), "must be a finite time [s]");
    }
  }
  if (from_s && to_s && *to_s <= *from_s) {
    throw invalid_argument("to_s", format_number(*to_s),
                           "must be > from_s = " + format_number(*from_s));
  }
}

}  // namespace

std::vector<ChannelComparison> ServiceCore::compare_runs(const CompareRequest& request) {
  check_compare_span(request.from_s, request.to_s);
  const std::vector<ChannelInfo> channels_a = run_channels(request.run_a);
  const std::vector<ChannelInfo> channels_b = run_channels(request.run_b);
  const auto has = [](const std::vector<ChannelInfo>& list, const std::string& name) {
    return std::any_of(list.begin(), list.end(),
                       [&](const ChannelInfo& info) { return info.name == name; });
  };
  const std::string a_name = "run " + std::to_string(request.run_a);
  const std::string b_name = "run " + std::to_string(request.run_b);
  std::vector<std::string> names = request.channels;
  if (names.empty()) {
    for (const auto& info : channels_a) {
      if (has(channels_b, info.name)) names.push_back(info.name);
    }
    if (names.empty()) {
      throw failed_precondition(a_name + " and " + b_name + " share no channel");
    }
  }
  if (series_ == nullptr) throw internal_error("this server has no series analyzer");
  std::vector<ChannelComparison> out;
  for (const auto& name : names) {
    for (const auto& [list, who] :
         {std::pair{&channels_a, &a_name}, std::pair{&channels_b, &b_name}}) {
      if (!has(*list, name)) {
        std::string known;
        for (const auto& info : *list) known += (known.empty() ? "" : ", ") + info.name;
        throw ServiceError(ErrorCode::kNotFound,
                           "channel = '" + name + "': " + *who + " has no such channel; it has " +
                               (known.empty() ? "none" : known),
                           "channels");
      }
    }
    const Channel a = read_run_channel(request.run_a, name);
    const Channel b = read_run_channel(request.run_b, name);
    ComparedSeries compared =
        compare_channel(a, b, name, a_name, b_name, request.from_s, request.to_s, false);
    out.push_back(std::move(compared.comparison));
  }
  // Round-off is judged among the compared channels, by the larger of the two peaks: a
  // channel real in either run is not round-off.
  std::vector<double> peaks;
  for (const auto& c : out) peaks.push_back(std::max(c.metrics.reference_peak, c.metrics.other_peak));
  const std::vector<bool> negligible = series_->negligible(names, peaks);
  for (std::size_t i = 0; i < out.size(); ++i) out[i].negligible = negligible[i];
  return out;
}

namespace {

std::string megabytes(std::int64_t bytes) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f MB", static_cast<double>(bytes) / 1e6);
  return text;
}

std::string id_list(const std::vector<std::int64_t>& ids) {
  std::string text;
  for (const auto id : ids) text += (text.empty() ? "" : ", ") + std::to_string(id);
  return text;
}

}  // namespace

void ServiceCore::log_deletion(const DeletionReport& report, const std::string& what) {
  if (report.dry_run || report.batch_ids.empty()) return;
  log_line("core", what + " deleted batch(es) " + id_list(report.batch_ids) + " (" +
                       std::to_string(report.run_ids.size()) + " runs, " +
                       std::to_string(report.decompositions) + " decompositions, " +
                       megabytes(report.sample_bytes) + " of samples; file " +
                       megabytes(report.file_bytes_before) + " -> " +
                       megabytes(report.file_bytes_after) + ")");
}

DeletionReport ServiceCore::delete_runs(const DeleteRequest& request) {
  if (request.run_ids.empty() && request.batch_ids.empty()) {
    throw invalid_argument("run_ids, batch_ids", "both empty",
                           "name at least one run or batch to delete");
  }
  for (const auto& [field, ids] : {std::pair{"run_ids", &request.run_ids},
                                   std::pair{"batch_ids", &request.batch_ids}}) {
    for (const auto id : *ids) {
      if (id <= 0) throw invalid_argument(field, std::to_string(id), "ids are > 0");
    }
  }
  std::set<std::int64_t> batches(request.batch_ids.begin(), request.batch_ids.end());
  for (const auto id : batches) (void)get_batch(id);  // NOT_FOUND for an unknown one
  const std::set<std::int64_t> named_runs(request.run_ids.begin(), request.run_ids.end());
  for (const auto id : named_runs) {
    const RunRecord run = get_run(id);
    if (batches.count(run.batch_id)) continue;
    const BatchRecord batch = get_batch(run.batch_id);
    std::vector<std::int64_t> missing;
    for (const auto member : batch.run_ids) {
      if (!named_runs.count(member)) missing.push_back(member);
    }
    if (!missing.empty()) {
      throw ServiceError(
          ErrorCode::kFailedPrecondition,
          "run_ids: run " + std::to_string(id) + " is one of the " +
              std::to_string(batch.run_ids.size()) + " runs of batch " +
              std::to_string(batch.id) + " (" + std::string(to_string(batch.kind)) + ": runs " +
              id_list(batch.run_ids) + "), and " + (missing.size() == 1 ? "run " : "runs ") +
              id_list(missing) + (missing.size() == 1 ? " is" : " are") +
              " not named; a batch is deleted whole, never split: name the batch "
              "(batch_ids) or all of its runs",
          "run_ids");
    }
    batches.insert(run.batch_id);
  }
  const std::vector<std::int64_t> ids(batches.begin(), batches.end());
  DeletionReport report = store_.delete_batches(ids, request.dry_run, true);
  if (!report.kept.empty()) {
    std::string reasons;
    for (const auto& kept : report.kept) {
      reasons += (reasons.empty() ? "" : "; ") + std::string("batch ") +
                 std::to_string(kept.batch_id) + ": " + kept.reason;
    }
    throw ServiceError(ErrorCode::kFailedPrecondition,
                       "nothing was deleted: " + reasons, "batch_ids");
  }
  log_deletion(report, "delete:");
  return report;
}

DeletionReport ServiceCore::prune(const PruneRequest& request) {
  if (!request.older_than_s && request.states.empty() && request.batch_ids.empty()) {
    throw invalid_argument("older_than_s, states, batch_ids", "all unset",
                           "give at least one criterion: prune never deletes everything unasked");
  }
  PruneFilter filter;
  if (request.older_than_s) {
    if (!std::isfinite(*request.older_than_s) || *request.older_than_s < 0.0) {
      throw invalid_argument("older_than_s", format_number(*request.older_than_s),
                             "must be a finite age >= 0 s");
    }
    filter.created_before = now_ms() - static_cast<TimestampMs>(*request.older_than_s * 1000.0);
  }
  for (std::size_t i = 0; i < request.states.size(); ++i) {
    if (!is_terminal(request.states[i])) {
      throw invalid_argument("states[" + std::to_string(i) + "]",
                             std::string(to_string(request.states[i])),
                             "allowed SUCCEEDED, FAILED, CANCELLED: active batches are never "
                             "pruned (cancel them first)");
    }
  }
  filter.states = request.states;
  for (const auto id : request.batch_ids) {
    if (id <= 0) throw invalid_argument("batch_ids", std::to_string(id), "ids are > 0");
  }
  filter.batch_ids = request.batch_ids;
  DeletionReport report = store_.delete_batches(store_.prunable_batches(filter), request.dry_run);
  log_deletion(report, "prune:");
  return report;
}

std::vector<PartComparison> ServiceCore::compare_decompositions(
    const DecompositionCompareRequest& request) {
  check_compare_span(request.from_s, request.to_s);
  if (request.decimation < 1 || request.decimation > kMaxDecimation) {
    throw invalid_argument("decimation", std::to_string(request.decimation),
                           "must be in [1, " + std::to_string(kMaxDecimation) + "] (0: 1)");
  }
  const std::string a_name = "the decomposition of batch " + std::to_string(request.batch_a) +
                             " group " + std::to_string(request.group_a);
  const std::string b_name = "the decomposition of batch " + std::to_string(request.batch_b) +
                             " group " + std::to_string(request.group_b);
  const std::vector<ChannelInfo> parts_a = decomposition_parts(request.batch_a, request.group_a);
  const std::vector<ChannelInfo> parts_b = decomposition_parts(request.batch_b, request.group_b);
  const auto has = [](const std::vector<ChannelInfo>& list, const std::string& name) {
    return std::any_of(list.begin(), list.end(),
                       [&](const ChannelInfo& info) { return info.name == name; });
  };
  std::vector<std::string> names = request.parts;
  if (names.empty()) {
    for (const auto& info : parts_a) {
      if (has(parts_b, info.name)) names.push_back(info.name);
    }
    if (names.empty()) throw failed_precondition(a_name + " and " + b_name + " share no part");
  }
  if (series_ == nullptr) throw internal_error("this server has no series analyzer");
  std::vector<PartComparison> out;
  std::int64_t series_samples = 0;
  for (const auto& name : names) {
    for (const auto& [list, who] : {std::pair{&parts_a, &a_name}, std::pair{&parts_b, &b_name}}) {
      if (!has(*list, name)) {
        std::string known;
        for (const auto& info : *list) known += (known.empty() ? "" : ", ") + info.name;
        throw ServiceError(ErrorCode::kNotFound,
                           "parts = '" + name + "': " + *who + " has no such part; it has " +
                               (known.empty() ? "none" : known),
                           "parts");
      }
    }
    const Channel a = read_decomposition_part(request.batch_a, request.group_a, name);
    const Channel b = read_decomposition_part(request.batch_b, request.group_b, name);
    ComparedSeries compared = compare_channel(a, b, name, a_name, b_name, request.from_s,
                                              request.to_s, request.include_series);
    PartComparison part;
    part.part = name;
    const auto dot = name.rfind('.');
    part.channel = dot == std::string::npos ? name : name.substr(0, dot);
    part.kind = dot == std::string::npos ? "" : name.substr(dot + 1);
    part.start_time_s = compared.comparison.start_time_s;
    part.dt_s = compared.dt * request.decimation;
    if (request.include_series) {
      const auto step = static_cast<std::size_t>(request.decimation);
      for (std::size_t i = 0; i < compared.reference.size(); i += step) {
        part.a.push_back(compared.reference[i]);
        part.b.push_back(compared.other[i]);
        part.difference.push_back(compared.other[i] - compared.reference[i]);
      }
      series_samples += 3 * static_cast<std::int64_t>(part.a.size());
    }
    part.comparison = std::move(compared.comparison);
    out.push_back(std::move(part));
  }
  if (series_samples > kMaxComparisonSeriesSamples) {
    const auto fits = (series_samples * request.decimation + kMaxComparisonSeriesSamples - 1) /
                      kMaxComparisonSeriesSamples;
    throw invalid_argument("decimation", std::to_string(request.decimation),
                           "the series of " + std::to_string(names.size()) + " parts would be " +
                               std::to_string(series_samples) + " samples (a, b and b - a); at "
                               "most " + std::to_string(kMaxComparisonSeriesSamples) +
                               " per request: ask for decimation >= " + std::to_string(fits) +
                               ", name fewer parts, or leave out the series");
  }
  std::vector<double> peaks;
  for (const auto& p : out) {
    peaks.push_back(std::max(p.comparison.metrics.reference_peak, p.comparison.metrics.other_peak));
  }
  const std::vector<bool> negligible = series_->negligible(names, peaks);
  for (std::size_t i = 0; i < out.size(); ++i) out[i].comparison.negligible = negligible[i];
  return out;
}

UploadResult ServiceCore::upload_measured_csv(UploadRequest request, std::string_view csv) {
  if (series_ == nullptr) throw internal_error("this server has no CSV reader");
  // The transport bounds the text (the HTTP body limit); upload_measured then applies the
  // sample limit to what it holds, as for gRPC uploads.
  try {
    request.channels = series_->read_csv(csv);
  } catch (const std::invalid_argument& e) {
    throw ServiceError(ErrorCode::kInvalidArgument, std::string("body = CSV: ") + e.what(), "body");
  }
  return upload_measured(request);
}

UploadResult ServiceCore::upload_measured(const UploadRequest& request) {
  if (request.case_name.empty()) {
    throw invalid_argument("case_name", "''", "a measured run needs a case label");
  }
  if (!(request.phase_deg >= 0.0 && request.phase_deg < 360.0)) {
    throw invalid_argument("phase_deg", format_number(request.phase_deg),
                           "must be in [0, 360) deg");
  }
  if (request.channels.empty()) {
    throw invalid_argument("channels", "none", "an upload needs at least one channel");
  }
  json metadata = parse_spec(request.metadata_json, "metadata_json");
  std::int64_t total = 0;
  std::set<std::string> names;
  for (std::size_t c = 0; c < request.channels.size(); ++c) {
    const Channel& channel = request.channels[c];
    const std::string field = "channels[" + std::to_string(c) + "]";
    if (channel.name.empty()) throw invalid_argument(field + ".name", "''", "must not be empty");
    if (!names.insert(channel.name).second) {
      throw invalid_argument(field + ".name", "'" + channel.name + "'", "appears twice");
    }
    if (!(channel.dt > 0.0) || !std::isfinite(channel.dt)) {
      throw invalid_argument(field + ".dt", format_number(channel.dt), "must be > 0 s");
    }
    if (!std::isfinite(channel.start_time)) {
      throw invalid_argument(field + ".start_time", format_number(channel.start_time),
                             "must be finite");
    }
    for (std::size_t i = 0; i < channel.values.size(); ++i) {
      if (!std::isfinite(channel.values[i])) {
        throw invalid_argument(field + ".values[" + std::to_string(i) + "]",
                               format_number(channel.values[i]), "samples must be finite");
      }
    }
    total += static_cast<std::int64_t>(channel.values.size());
  }
  if (total > options_.max_upload_samples) {
    throw too_large("upload of " + std::to_string(total) + " samples (" +
                    std::to_string(total * 8 / (1024 * 1024)) + " MiB) exceeds the limit of " +
                    std::to_string(options_.max_upload_samples) + " samples");
  }

  std::int64_t batch_id = 0;
  if (request.batch_id) {
    const BatchRecord batch = get_batch(*request.batch_id);
    const json made_by = json::parse(batch.request_json, nullptr, false);
    if (!(made_by.is_object() && made_by.value("measured", false))) {
      // A simulated batch's phases are all its own runs: a record cannot join it, and the
      // phase conflict that follows would not say why.
      throw invalid_argument("batch_id", std::to_string(batch.id),
                             "batch " + std::to_string(batch.id) +
                                 " holds simulated runs; a measured record joins only a batch "
                                 "of measured records (upload the first record without "
                                 "batch_id to start one, then its twins into that batch), and "
                                 "a measured pair is set beside a simulated one by comparing "
                                 "the two (CompareRuns per run, or the dashboard's pair "
                                 "comparison)");
    }
    if (request.group_index < 0 || request.group_index >= batch.group_count) {
      throw invalid_argument("group_index", std::to_string(request.group_index),
                             "batch " + std::to_string(batch.id) + " has groups 0 to " +
                                 std::to_string(batch.group_count - 1));
    }
    if (std::find(batch.phases_deg.begin(), batch.phases_deg.end(), request.phase_deg) ==
        batch.phases_deg.end()) {
      throw invalid_argument("phase_deg", format_number(request.phase_deg),
                             "batch " + std::to_string(batch.id) + " takes phases " +
                                 phase_list_text(batch.phases_deg));
    }
    batch_id = batch.id;
  } else {
    NewBatch batch;
    batch.kind = request.new_batch_kind;
    if (batch.kind == BatchKind::kSweep) {
      throw invalid_argument("new_batch_kind", "sweep", "allowed single, pair or four_phase");
    }
    batch.phases_deg = batch.kind == BatchKind::kSingle ? std::vector<double>{request.phase_deg}
                       : batch.kind == BatchKind::kPair ? kPairPhases
                                                        : kFourPhases;
    if (std::find(batch.phases_deg.begin(), batch.phases_deg.end(), request.phase_deg) ==
        batch.phases_deg.end()) {
      throw invalid_argument("phase_deg", format_number(request.phase_deg),
                             "a " + std::string(to_string(batch.kind)) + " batch takes phases " +
                                 phase_list_text(batch.phases_deg));
    }
    if (request.group_index != 0) {
      throw invalid_argument("group_index", std::to_string(request.group_index),
                             "a new batch has one group, 0");
    }
    batch.group_count = 1;
    batch.label = request.case_name + " measured";
    batch.request_json = json{{"kind", to_string(batch.kind)}, {"measured", true}}.dump();
    batch_id = store_.create_batch(batch, {})->id;
  }
  metadata["name"] = request.case_name;
  metadata["phase_deg"] = request.phase_deg;
  metadata["source"] = "MEASURED";
  NewRun run;
  run.group_index = request.group_index;
  run.case_name = request.case_name;
  run.phase_deg = request.phase_deg;
  run.source = RunSource::kMeasured;
  run.spec_json = canonical_json(metadata);
  run.spec_hash = sha256_hex(run.spec_json);
  run.engine_version = kMeasuredVersion;
  const auto run_id = store_.insert_measured_run(batch_id, run, request.channels);
  if (!run_id) {
    throw failed_precondition("batch " + std::to_string(batch_id) + " group " +
                              std::to_string(request.group_index) + " already has a run at phase " +
                              format_number(request.phase_deg));
  }
  on_run_changed(*run_id);
  UploadResult result{get_run(*run_id), get_batch(batch_id)};
  return result;
}

}  // namespace basintwin::server
