#include "server/core/calibrations.hpp"

#include <algorithm>
#include <cmath>

#include "server/common/log.hpp"
#include "server/core/interfaces.hpp"
#include "server/core/service.hpp"

namespace basintwin::server {

using nlohmann::json;

namespace {

using Clock = std::chrono::steady_clock;

// Stored runs and pairs through the core's read calls.
class CoreRecords final : public StoredRecords {
 public:
  explicit CoreRecords(ServiceCore& core) : core_(core) {}
  std::vector<Channel> run_channels(std::int64_t run_id) const override {
    std::vector<Channel> out;
    for (const auto& info : core_.run_channels(run_id)) {
      out.push_back(core_.read_run_channel(run_id, info.name));
    }
    return out;
  }
  std::pair<std::int64_t, std::int64_t> pair_runs(std::int64_t batch_id) const override {
    const BatchRecord batch = core_.get_batch(batch_id);
    if (batch.kind == BatchKind::kSingle) {
      throw failed_precondition("batch " + std::to_string(batch_id) +
                                " is a single run, not a crest/trough pair");
    }
    std::optional<std::int64_t> crest, trough;
    for (const auto& run : core_.store().group_runs(batch_id, 0)) {
      if (run.phase_deg == 0.0) crest = run.id;
      if (run.phase_deg == 180.0) trough = run.id;
    }
    if (!crest || !trough) {
      throw failed_precondition("batch " + std::to_string(batch_id) +
                                " has no crest (0 deg) and trough (180 deg) run in group 0");
    }
    return {*crest, *trough};
  }

 private:
  ServiceCore& core_;
};

std::string page_token_of(std::int64_t id) { return "c" + std::to_string(id); }

std::int64_t after_of(const std::string& token) {
  if (token.empty()) return 0;
  const bool digits =
      token.size() > 1 && token[0] == 'c' &&
      std::all_of(token.begin() + 1, token.end(), [](char c) { return c >= '0' && c <= '9'; });
  if (!digits || token.size() > 20) {
    throw invalid_argument("page_token", "'" + token.substr(0, 40) + "'",
                           "must be empty or a next_page_token returned by the same list call");
  }
  return std::stoll(token.substr(1));
}

}  // namespace

Calibrations::Calibrations(ServiceCore& core, CalibrationEngine& engine, CalibrationOptions options)
    : core_(core),
      engine_(engine),
      options_(options),
      store_(core.store()),
      records_(std::make_unique<CoreRecords>(core)) {
  if (options_.threads < 1 || options_.threads > 256) {
    throw std::invalid_argument("calibration-threads = " + std::to_string(options_.threads) +
                                ": must be in [1, 256]");
  }
  if (!(options_.time_limit_s >= 0.0) || !std::isfinite(options_.time_limit_s)) {
    throw std::invalid_argument("calibration-time-limit = " + format_number(options_.time_limit_s) +
                                ": must be >= 0 s (0: no limit)");
  }
  if (options_.max_attempts < 1) {
    throw std::invalid_argument("max-attempts = " + std::to_string(options_.max_attempts) +
                                ": must be >= 1");
  }
}

Calibrations::~Calibrations() { shutdown(); }

void Calibrations::start() {
  std::lock_guard lock(mutex_);
  if (started_) return;
  started_ = true;
  for (const auto id : store_.requeue_interrupted(options_.max_attempts)) {
    log_line("calibration", "calibration " + std::to_string(id) +
                                " was interrupted by a stop of the server: queued again, it "
                                "starts from the beginning");
  }
  thread_ = std::thread([this] { job_loop(); });
}

void Calibrations::shutdown() {
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;
    stopping_ = true;
    drain_requested_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

CalibrationRecord Calibrations::submit(const std::string& spec_json, const std::string& label) {
  const json doc = json::parse(spec_json, nullptr, false);
  if (doc.is_discarded() || !doc.is_object()) {
    throw invalid_argument("spec_json", doc.is_discarded() ? "not JSON" : "not an object",
                           "a calibration spec: a JSON object (docs/calibration.md)");
  }
  CalibrationSummary summary;
  try {
    summary = engine_.check(spec_json, *records_);
  } catch (const SpecError& e) {
    throw ServiceError(ErrorCode::kInvalidArgument, std::string("spec_json: ") + e.what(),
                       e.field());
  } catch (const ServiceError&) {
    throw;
  } catch (const std::exception& e) {
    throw ServiceError(ErrorCode::kInvalidArgument,
                       std::string("spec_json: the calibration spec was refused: ") + e.what());
  }
  std::lock_guard lock(mutex_);  // one submission at a time: the floater id check holds
  const std::string& id = summary.calibrated_floater;
  const std::string taken = engine_.floater_taken(id);
  if (!taken.empty()) {
    throw invalid_argument("calibrated_id", json(id).dump(),
                           "an id no floater of this server has (it is " + taken +
                               "): the fitted floater is saved under it for cases to name");
  }
  if (const auto other = store_.find_by_floater(id)) {
    const auto c = store_.get(*other);
    throw invalid_argument(
        "calibrated_id", json(id).dump(),
        "an id no other calibration fits (calibration " + std::to_string(*other) + ", " +
            std::string(c ? to_string(c->state) : "?") +
            ", gives its fitted floater this id): name this fit's floater otherwise");
  }
  NewCalibration row;
  row.name = summary.name;
  row.label = label;
  row.spec_json = doc.dump();
  row.base_floater = summary.base_floater;
  row.calibrated_floater = id;
  const std::int64_t new_id = store_.insert(row);
  log_line("calibration", "calibration " + std::to_string(new_id) + " (" + summary.name +
                              ") queued: " + std::to_string(summary.parameters) + " parameters, " +
                              std::to_string(summary.targets) + " targets, " +
                              std::to_string(summary.cases) + " cases, floater " + id);
  const auto record = store_.get(new_id);
  if (record) publish(*record);
  wake_.notify_all();
  return *record;
}

CalibrationRecord Calibrations::get(std::int64_t id, bool details) {
  auto record = store_.get(id, details);
  if (!record) throw not_found("calibration", id);
  return *record;
}

CalibrationPage Calibrations::list(std::optional<RunState> state, int page_size,
                                   const std::string& page_token) {
  if (page_size < 0 || page_size > options_.max_page_size) {
    throw invalid_argument("page_size", std::to_string(page_size),
                           "must be in [0, " + std::to_string(options_.max_page_size) +
                               "] (0: the default of " +
                               std::to_string(options_.default_page_size) + ")");
  }
  const int size = page_size == 0 ? options_.default_page_size : page_size;
  CalibrationPage page;
  page.calibrations = store_.list(state, after_of(page_token), size + 1);
  if (static_cast<int>(page.calibrations.size()) > size) {
    page.calibrations.resize(static_cast<std::size_t>(size));
    page.next_page_token = page_token_of(page.calibrations.back().id);
  }
  return page;
}

CalibrationRecord Calibrations::cancel(std::int64_t id) {
  const CalibrationRecord record = get(id);
  if (is_terminal(record.state)) {
    throw failed_precondition("calibration " + std::to_string(id) + " already ended " +
                              std::string(to_string(record.state)));
  }
  {
    std::lock_guard lock(mutex_);
    if (running_ == id) {
      cancel_requested_ = true;
      log_line("calibration", "calibration " + std::to_string(id) + ": cancel requested");
      return get(id);
    }
  }
  if (store_.cancel_queued(id)) {
    log_line("calibration", "calibration " + std::to_string(id) + " cancelled before it started");
    publish(id);
    return get(id);
  }
  // It started or ended in between.
  {
    std::lock_guard lock(mutex_);
    if (running_ == id) cancel_requested_ = true;
  }
  return get(id);
}

Subscription Calibrations::watch(std::int64_t id, Callback callback) {
  const CalibrationRecord current = get(id);
  auto shared = std::make_shared<Callback>(std::move(callback));
  Subscription subscription =
      add_watcher(id, [shared](const CalibrationRecord& r) { (*shared)(r); });
  (*shared)(get(id));
  (void)current;
  return subscription;
}

Subscription Calibrations::watch_all(Callback callback) {
  return add_watcher(0, std::move(callback));
}

Subscription Calibrations::add_watcher(std::int64_t id, Callback callback) {
  auto entry = std::make_shared<Watcher>();
  entry->id = id;
  entry->callback = std::move(callback);
  std::uint64_t key = 0;
  {
    std::lock_guard lock(watchers_->mutex);
    key = watchers_->next++;
    watchers_->entries.emplace(key, entry);
  }
  return Subscription([weak = std::weak_ptr<Watchers>(watchers_), key, entry] {
    if (const auto alive = weak.lock()) {
      std::lock_guard lock(alive->mutex);
      alive->entries.erase(key);
    }
    std::lock_guard lock(entry->mutex);  // waits for a callback in flight
    entry->active = false;
  });
}

void Calibrations::publish(const CalibrationRecord& record) {
  std::vector<std::shared_ptr<Watcher>> targets;
  {
    std::lock_guard lock(watchers_->mutex);
    for (const auto& [key, entry] : watchers_->entries) {
      if (entry->id == 0 || entry->id == record.id) targets.push_back(entry);
    }
  }
  for (const auto& entry : targets) {
    std::lock_guard lock(entry->mutex);
    if (!entry->active) continue;
    try {
      entry->callback(record);
    } catch (const std::exception& e) {
      log_line("calibration", std::string("a watcher's callback failed: ") + e.what());
    }
  }
}

void Calibrations::publish(std::int64_t id) {
  if (const auto record = store_.get(id)) publish(*record);
}

void Calibrations::job_loop() {
  for (;;) {
    std::int64_t next = 0;
    {
      std::unique_lock lock(mutex_);
      for (;;) {
        if (stopping_) return;
        lock.unlock();
        const auto queued = store_.queued_ids();
        lock.lock();
        if (stopping_) return;
        if (!queued.empty()) {
          next = queued.front();
          break;
        }
        wake_.wait_for(lock, std::chrono::seconds(5));
      }
    }
    try {
      run_one(next);
    } catch (const std::exception& e) {
      // A storage failure: logged; the row stays as it was and is found again at restart.
      log_line("calibration", "calibration " + std::to_string(next) + ": " + e.what());
      std::unique_lock lock(mutex_);
      running_ = 0;
      wake_.wait_for(lock, std::chrono::seconds(1));
    }
  }
}

void Calibrations::run_one(std::int64_t id) {
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;
    if (!store_.mark_running(id)) return;  // cancelled in between
    running_ = id;
    cancel_requested_ = false;
  }
  const std::string spec_json = get(id, true).spec_json;
  CalibrationRecord record = get(id);  // without the spec: what watchers get
  publish(record);
  log_line("calibration", "calibration " + std::to_string(id) + " (" + record.name +
                              ") started, attempt " + std::to_string(record.attempts));
  const auto t0 = Clock::now();
  std::atomic<bool> over_time{false};
  auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  CalibrationJob job;
  job.threads = options_.threads;
  job.cancelled = [&] {
    if (cancel_requested_ || drain_requested_) return true;
    if (options_.time_limit_s > 0.0 && elapsed() > options_.time_limit_s) over_time = true;
    return over_time.load();
  };
  std::mutex progress_mutex;
  auto last_publish = Clock::now() - options_.progress_interval;
  job.on_progress = [&](const json& progress, bool iteration_end) {
    std::lock_guard lock(progress_mutex);
    const auto now = Clock::now();
    if (!iteration_end && now - last_publish < options_.progress_interval) return;
    last_publish = now;
    record.progress_json = progress.dump();
    if (iteration_end) store_.update_progress(id, record.progress_json);
    publish(record);
  };

  CalibrationOutcomeRecord outcome;
  std::optional<CalibrationOutput> output;
  std::string error;
  try {
    output = engine_.run(spec_json, *records_, job);
  } catch (const std::exception& e) {
    error = e.what();
  }
  {
    std::lock_guard lock(progress_mutex);
    outcome.progress_json = record.progress_json;
  }
  const bool drained = drain_requested_;
  const bool cancelled = cancel_requested_;
  {
    std::lock_guard lock(mutex_);
    running_ = 0;
  }
  if (drained && !output) {
    store_.requeue(id);
    log_line("calibration", "calibration " + std::to_string(id) +
                                " stopped by the drain: queued again (it starts over)");
    publish(id);
    return;
  }
  if (cancelled && !output) {
    outcome.state = RunState::kCancelled;
    outcome.error = "cancelled by a client after " + format_number(std::round(elapsed())) + " s";
  } else if (over_time && !output) {
    outcome.state = RunState::kFailed;
    outcome.error = "stopped at this server's calibration time limit of " +
                    format_number(options_.time_limit_s) + " s (serve --calibration-time-limit)";
  } else if (!output) {
    outcome.state = RunState::kFailed;
    outcome.error = error.empty() ? "the fit failed" : error;
  } else {
    outcome.progress_json = output->progress.dump();
    outcome.result_json = output->result.dump();
    outcome.history_json = output->history.dump();
    outcome.curves_json = output->curves.dump();
    outcome.floater_json = output->floater.dump();
    if (output->failed) {
      outcome.state = RunState::kFailed;
      outcome.error = "the fit failed (Ceres FAILURE): " + output->message;
    } else {
      outcome.state = RunState::kSucceeded;
      // Saved before SUCCEEDED is visible, so a client that sees it can name the floater.
      try {
        engine_.save_floater(record.calibrated_floater, output->floater);
      } catch (const std::exception& e) {
        json result = output->result;
        result["warnings"].push_back(std::string("the fitted floater was not saved: ") + e.what());
        outcome.result_json = result.dump();
      }
    }
  }
  store_.finish(id, outcome);
  log_line("calibration", "calibration " + std::to_string(id) + " " +
                              std::string(to_string(outcome.state)) +
                              (outcome.error.empty() ? "" : ": " + outcome.error) + " after " +
                              format_number(std::round(elapsed() * 10.0) / 10.0) + " s");
  publish(id);
}

}  // namespace basintwin::server
