#include "server/executor/executor.hpp"

#include <boost/asio/post.hpp>
#include <cmath>
#include <cstdio>
#include <set>
#include <stdexcept>
#include <string>

#include "server/common/log.hpp"
#include "server/executor/runs_text.hpp"

namespace basintwin::server {

namespace {

constexpr int kMaxWorkers = 256;

// Why a run's output cannot be stored, or "" when it can.
std::string output_problem(const RunOutput& output) {
  std::set<std::string> names;
  for (const Channel& channel : output.channels) {
    if (channel.name.empty()) return "the engine returned a channel with an empty name";
    if (!names.insert(channel.name).second) {
      return "the engine returned channel '" + channel.name + "' twice";
    }
    if (!(channel.dt > 0.0) || !std::isfinite(channel.dt)) {
      return "channel '" + channel.name + "' has dt = " + std::to_string(channel.dt) +
             " s; it must be finite and > 0";
    }
    if (!std::isfinite(channel.start_time)) {
      return "channel '" + channel.name + "' has a start time that is not finite";
    }
  }
  return "";
}

}  // namespace

void validate(const ExecutorOptions& options) {
  if (options.workers < 1 || options.workers > kMaxWorkers) {
    throw std::invalid_argument("workers = " + std::to_string(options.workers) +
                                " is out of range; allowed 1 to " + std::to_string(kMaxWorkers));
  }
  if (options.progress_interval.count() < 0) {
    throw std::invalid_argument(
        "progress_interval = " + std::to_string(options.progress_interval.count()) +
        " ms must be >= 0");
  }
  if (options.run_time_limit.count() < 0) {
    throw std::invalid_argument(
        "run_time_limit = " + std::to_string(options.run_time_limit.count()) +
        " ms must be >= 0 (0: no limit)");
  }
  if (!(options.progress_step > 0.0 && options.progress_step <= 1.0)) {
    throw std::invalid_argument("progress_step = " + std::to_string(options.progress_step) +
                                " must be in (0, 1]");
  }
}

LocalRunExecutor::LocalRunExecutor(Store& store, RunEngine& engine, ExecutorOptions options,
                                   RunListener listener)
    : store_(store),
      engine_(engine),
      options_((validate(options), options)),
      listener_(std::move(listener)),
      pool_(static_cast<std::size_t>(options.workers)) {}

LocalRunExecutor::~LocalRunExecutor() { shutdown(std::chrono::milliseconds(0)); }

int LocalRunExecutor::recover() {
  const auto requeued = store_.requeue_interrupted();
  if (!requeued.empty()) {
    log_line("executor", std::to_string(requeued.size()) +
                             " run(s) interrupted by the last shutdown or crash queued again: " +
                             runs_text(store_, requeued));
  }
  started_ = true;
  for (const auto run_id : store_.queued_run_ids()) enqueue(run_id);
  return static_cast<int>(requeued.size());
}

void LocalRunExecutor::enqueue(std::int64_t run_id) {
  if (!started_ || stopping_) return;
  boost::asio::post(pool_, [this, run_id] { execute(run_id); });
}

bool LocalRunExecutor::request_cancel(std::int64_t run_id) {
  std::lock_guard lock(mutex_);
  const auto it = jobs_.find(run_id);
  if (it == jobs_.end()) return false;
  it->second->cancel = true;
  return true;
}

int LocalRunExecutor::running_count() const {
  std::lock_guard lock(mutex_);
  return static_cast<int>(jobs_.size());
}

void LocalRunExecutor::shutdown(std::chrono::milliseconds grace) {
  stopping_ = true;
  {
    std::unique_lock lock(mutex_);
    if (joined_) return;
    if (!idle_.wait_for(lock, grace, [this] { return jobs_.empty(); })) {
      log_line("executor", std::to_string(jobs_.size()) +
                               " run(s) still running after the grace period; interrupting "
                               "them (they run again at the next start)");
      for (auto& [run_id, job] : jobs_) job->interrupt = true;
    }
  }
  pool_.join();
  std::lock_guard lock(mutex_);
  joined_ = true;
}

void LocalRunExecutor::notify(const std::optional<RunRecord>& run) {
  if (!run || !listener_) return;
  try {
    listener_(*run);
  } catch (const std::exception& e) {
    log_line("executor", "listener failed for run " + std::to_string(run->id) + ": " + e.what());
  } catch (...) {
    log_line("executor", "listener failed for run " + std::to_string(run->id));
  }
}

void LocalRunExecutor::execute(std::int64_t run_id) {
  if (stopping_) return;
  // The job is registered before the run is claimed, so that a cancel arriving between the
  // claim and the engine call still finds it.
  auto job = std::make_shared<Job>();
  {
    std::lock_guard lock(mutex_);
    if (!jobs_.emplace(run_id, job).second) return;  // already executing (posted twice)
  }
  try {
    if (const auto run = store_.mark_running(run_id)) {
      notify(run);
      run_claimed(*run, *job);
    }
  } catch (const std::exception& e) {
    log_line("executor", "run " + std::to_string(run_id) + ": " + e.what());
  } catch (...) {
    log_line("executor", "run " + std::to_string(run_id) + ": unknown error");
  }
  std::lock_guard lock(mutex_);
  jobs_.erase(run_id);
  idle_.notify_all();
}

void LocalRunExecutor::run_claimed(const RunRecord& run, Job& job) {
  const std::int64_t run_id = run.id;

  using Clock = std::chrono::steady_clock;
  double stored_fraction = 0.0;
  auto stored_at = Clock::now();
  RunContext context;
  context.run_id = run_id;
  context.work_root = options_.work_root;
  const auto started = Clock::now();
  const auto limit = options_.run_time_limit;
  bool timed_out = false;
  context.cancelled = [&] {
    if (job.cancel.load() || job.interrupt.load()) return true;
    if (limit.count() > 0 && !timed_out && Clock::now() - started > limit) timed_out = true;
    return timed_out;
  };
  context.report_progress = [&](double fraction) {
    if (!std::isfinite(fraction)) return;
    const auto now = Clock::now();
    const bool due = fraction - stored_fraction >= options_.progress_step &&
                     now - stored_at >= options_.progress_interval;
    if (!due) return;
    stored_fraction = fraction;
    stored_at = now;
    notify(store_.update_progress(run_id, fraction));
  };

  const auto stop_if_asked = [&]() {
    if (job.cancel) {
      notify(store_.cancel_run(run_id));
      return true;
    }
    if (job.interrupt) {
      notify(store_.requeue_run(run_id));
      return true;
    }
    return false;
  };

  const auto limit_message = [&] {
    char seconds[32];
    std::snprintf(seconds, sizeof seconds, "%g", static_cast<double>(limit.count()) / 1000.0);
    return std::string("the run exceeded its wall-time limit of ") + seconds +
           " s (serve --run-time-limit) and was stopped";
  };
  std::string error;
  try {
    RunOutput output = engine_.run(run.spec_json, context);
    if (stop_if_asked()) return;
    if (timed_out) throw std::runtime_error(limit_message());
    error = output_problem(output);
    if (error.empty()) {
      notify(store_.complete_run(run_id, output.channels, output.engine_version));
      return;
    }
  } catch (const std::exception& e) {
    error = timed_out ? limit_message() : e.what();
  } catch (...) {
    error = "the engine failed with an exception that is not a std::exception";
  }
  if (stop_if_asked()) return;
  // The core logs the FAILED line with the error (docs/server.md, Logs).
  notify(store_.fail_run(run_id, error));
}

RunExecutorFactory local_executor_factory(ExecutorOptions options) {
  validate(options);
  return [options](Store& store, RunEngine& engine, RunExecutor::RunListener listener) {
    return std::make_unique<LocalRunExecutor>(store, engine, options, std::move(listener));
  };
}

}  // namespace basintwin::server
