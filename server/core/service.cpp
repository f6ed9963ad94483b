#include "server/core/service.hpp"

#include <nlohmann/json.hpp>
#include <stdexcept>

#include "server/core/spec.hpp"

namespace basintwin::server {

using nlohmann::json;

std::string RunEngine::canonicalize_variant(const std::string& base_spec_json,
                                            const std::vector<SpecEdit>& edits) const {
  json spec = json::parse(base_spec_json);
  for (const auto& edit : edits) {
    spec[json::json_pointer(edit.pointer)] = json::parse(edit.value_json);
  }
  return canonicalize(canonical_json(spec));
}

RunEstimate RunEngine::estimate(const std::string&) const { return {}; }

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
      options_((validate(options), options)),
      store_((std::filesystem::create_directories(data_dir), data_dir), options.store),
      publisher_(store_),
      decomposer_(store_, analyzer, publisher_, options_.work_threads),
      leases_(store_, options_.lease, options_.max_upload_samples, *this),
      submissions_(store_, engine_, options_),
      listing_(store_, options_),
      results_(store_, series),
      comparisons_(results_, series),
      uploads_(store_, series, options_.max_upload_samples, *this),
      retention_(store_),
      make_executor_(required(std::move(make_executor))) {}

ServiceCore::~ServiceCore() { shutdown(std::chrono::milliseconds(0)); }

void ServiceCore::start() {
  decomposer_.start();
  leases_.renew_all();
  executor_owner_ =
      make_executor_(store_, engine_, [this](const RunRecord& run) { run_changed(run); });
  // Published before recover(): a submission that stored its runs before recover() scans the
  // store is found by the scan, one that stores them after is enqueued by its own call.
  executor_ = executor_owner_.get();
  executor_owner_->recover();
  leases_.start_reaper();
  decomposer_.schedule_unfinished();
}

void ServiceCore::shutdown(std::chrono::milliseconds grace) {
  leases_.stop_reaper();
  if (executor_owner_) executor_owner_->shutdown(grace);
  decomposer_.shutdown();
}

void ServiceCore::run_changed(const RunRecord& run) {
  if (publisher_.run_changed(run) && run.state == RunState::kSucceeded) {
    decomposer_.schedule(run.batch_id, run.group_index);
  }
}

void ServiceCore::enqueue(std::int64_t run_id) {
  if (RunExecutor* executor = executor_.load()) executor->enqueue(run_id);
}

SubmitResult ServiceCore::announce(const StoredSubmission& stored) {
  const BatchRecord& created = stored.batch;
  SubmitResult result;
  result.batch = created;
  result.reused_runs = stored.reused_runs;
  // Every record is published before any run is queued, so watchers of everything see the
  // new records before a worker changes them; each run is read once.
  for (const auto id : created.run_ids) {
    if (auto run = publisher_.publish_new_run(id)) result.runs.push_back(std::move(*run));
  }
  if (publisher_.has_batch_watchers(created.id)) publisher_.publish_batch(created.id);
  for (const auto& run : result.runs) {
    publisher_.log_state(run);
    if (run.state == RunState::kQueued) enqueue(run.id);
  }
  decomposer_.schedule_batch(created);
  return result;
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
  if (const auto cancelled = store_.cancel_run(run_id)) {
    if (RunExecutor* executor = executor_.load()) executor->request_cancel(run_id);
    run_changed(*cancelled);
    return *cancelled;
  }
  return get_run(run_id);
}

BatchRecord ServiceCore::cancel_batch(std::int64_t batch_id) {
  const BatchRecord batch = get_batch(batch_id);
  int cancelled = 0;
  for (const auto id : batch.run_ids) {
    if (const auto run = store_.cancel_run(id)) {
      if (RunExecutor* executor = executor_.load()) executor->request_cancel(id);
      run_changed(*run);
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

}  // namespace basintwin::server
