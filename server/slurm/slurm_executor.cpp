#include "server/slurm/slurm_executor.hpp"

#include <stdexcept>
#include <utility>

#include "server/common/log.hpp"
#include "server/executor/runs_text.hpp"

namespace basintwin::server::slurm {
namespace {

void log(const std::string& message) { log_line("slurm", message); }

std::string run_text(std::int64_t run_id) { return "run " + std::to_string(run_id); }

}  // namespace

int validate(const SlurmExecutorOptions& options, const SlurmClient& client) {
  if (options.partition.empty()) {
    throw std::invalid_argument(
        "slurm-partition is empty: --executor slurm needs --slurm-partition P");
  }
  if (options.worker_server.empty()) {
    throw std::invalid_argument("slurm-worker-server is empty: the address workers dial is needed");
  }
  if (options.worker_binary.empty())
    throw std::invalid_argument("the worker binary's path is empty");
  if (options.data_dir.empty()) throw std::invalid_argument("the data directory is empty");
  if (options.cpus < 1) {
    throw std::invalid_argument("slurm-cpus = " + std::to_string(options.cpus) + ": must be >= 1");
  }
  if (options.poll_interval.count() <= 0)
    throw std::invalid_argument("the Slurm poll interval must be > 0");
  if (options.account.find_first_of(" \t\n,") != std::string::npos) {
    throw std::invalid_argument("slurm-account = '" + options.account +
                                "': an account name has no blanks or commas");
  }
  std::optional<long long> time_limit;
  if (!options.time_limit.empty()) {
    try {
      time_limit = parse_time_limit(options.time_limit);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("slurm-time: ") + e.what());
    }
  }
  PartitionInfo partition;
  try {
    partition = client.partition(options.partition);
  } catch (const SlurmError& e) {
    throw std::invalid_argument("slurm-partition = '" + options.partition + "': " + e.what());
  }
  const int node_cpus = client.max_cpus_per_node(options.partition);
  int allowed = node_cpus;
  if (partition.max_cpus_per_node) allowed = std::min(allowed, *partition.max_cpus_per_node);
  if (allowed > 0 && options.cpus > allowed) {
    // A job asking for more CPUs than any node has pends forever.
    throw std::invalid_argument("slurm-cpus = " + std::to_string(options.cpus) + ": partition '" +
                                options.partition + "' offers at most " + std::to_string(allowed) +
                                " CPUs on one node; allowed 1 to " + std::to_string(allowed));
  }
  if (time_limit && partition.max_time_seconds && *time_limit > *partition.max_time_seconds) {
    throw std::invalid_argument("slurm-time = " + options.time_limit + ": above partition '" +
                                options.partition + "''s MaxTime " + partition.max_time_text);
  }
  if (partition.state != "UP") {
    log("warning: partition '" + options.partition + "' is " + partition.state +
        ": jobs wait until it is UP");
  }
  return allowed;
}

SlurmExecutor::SlurmExecutor(Store& store, SlurmExecutorOptions options, RunListener listener)
    : store_(store),
      options_(std::move(options)),
      listener_(std::move(listener)),
      client_(options_.commands) {
  node_cpus_ = validate(options_, client_);
  options_.data_dir = std::filesystem::absolute(options_.data_dir);
  std::filesystem::create_directories(options_.data_dir / "logs");
  log("partition " + options_.partition + ", " + std::to_string(options_.cpus) + " CPU(s) per job" +
      (options_.time_limit.empty() ? std::string() : ", time limit " + options_.time_limit) +
      (options_.account.empty() ? std::string() : ", account " + options_.account) +
      "; workers dial " + options_.worker_server + "; job output in " +
      (options_.data_dir / "logs").string());
}

SlurmExecutor::~SlurmExecutor() { shutdown(std::chrono::milliseconds(0)); }

std::filesystem::path SlurmExecutor::output_file(const std::string& job_id) const {
  return options_.data_dir / "logs" / ("slurm-" + job_id + ".out");
}

int SlurmExecutor::recover() {
  const auto requeued = store_.requeue_interrupted();
  if (!requeued.empty()) {
    log(std::to_string(requeued.size()) +
        " run(s) a local executor left RUNNING queued again: " + runs_text(store_, requeued));
  }
  {
    std::lock_guard lock(mutex_);
    std::string attached;
    for (const RunRecord& run : store_.runs_with_executor_job()) {
      if (is_terminal(run.state)) continue;
      Tracked t;
      t.job_id = run.executor_job;
      // A RUNNING run was started by this job's worker; a QUEUED one that was started before
      // may be waiting for a new job (its lease expired before the restart): counting the last
      // attempt as this job's makes an ended job lead to a new one, not to FAILED.
      t.attempts_at_submit = run.attempts > 0 ? run.attempts - 1 : 0;
      tracked_[run.id] = t;
      attached += (attached.empty() ? "" : ", ") + run_text(run.id) + " -> job " + t.job_id;
    }
    if (!attached.empty()) log("re-attached to Slurm jobs: " + attached);
    for (const std::int64_t id : store_.queued_run_ids()) {
      if (tracked_.count(id) == 0) to_submit_.insert(id);
    }
    started_ = true;
  }
  thread_ = std::thread([this] { loop(); });
  return static_cast<int>(requeued.size());
}

void SlurmExecutor::enqueue(std::int64_t run_id) {
  std::lock_guard lock(mutex_);
  if (!started_ || stopping_) return;
  to_submit_.insert(run_id);
  wake_.notify_all();
}

bool SlurmExecutor::request_cancel(std::int64_t run_id) {
  std::lock_guard lock(mutex_);
  to_submit_.erase(run_id);
  if (tracked_.count(run_id) == 0 || stopping_) return false;
  to_cancel_.insert(run_id);
  cancelled_.insert(run_id);
  wake_.notify_all();
  return true;
}

void SlurmExecutor::shutdown(std::chrono::milliseconds /*grace*/) {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    wake_.notify_all();
  }
  if (thread_.joinable()) thread_.join();
}

int SlurmExecutor::running_count() const {
  std::lock_guard lock(mutex_);
  return static_cast<int>(tracked_.size());
}

void SlurmExecutor::notify(const std::optional<RunRecord>& run) {
  if (!run || !listener_) return;
  try {
    listener_(*run);
  } catch (const std::exception& e) {
    log("listener failed for " + run_text(run->id) + ": " + e.what());
  }
}

void SlurmExecutor::loop() {
  auto next_poll = std::chrono::steady_clock::now();
  while (true) {
    {
      std::unique_lock lock(mutex_);
      wake_.wait_until(lock, next_poll,
                       [this] { return stopping_ || !to_submit_.empty() || !to_cancel_.empty(); });
      if (stopping_) return;
    }
    try {
      process_cancels();
      submit_pending();
      if (std::chrono::steady_clock::now() >= next_poll) {
        {
          // Submissions that failed are tried again once per poll interval, not in a loop.
          std::lock_guard lock(mutex_);
          to_submit_.merge(retry_submit_);
          retry_submit_.clear();
        }
        poll();
        next_poll = std::chrono::steady_clock::now() + options_.poll_interval;
      }
    } catch (const std::exception& e) {
      // A store error (disk full, say) must not end the thread: log and try again next poll.
      log(std::string("error: ") + e.what());
      next_poll = std::chrono::steady_clock::now() + options_.poll_interval;
    }
    ++loop_passes_;
  }
}

void SlurmExecutor::process_cancels() {
  std::vector<std::pair<std::int64_t, std::string>> jobs;
  {
    std::lock_guard lock(mutex_);
    for (const std::int64_t id : to_cancel_) {
      if (auto it = tracked_.find(id); it != tracked_.end())
        jobs.emplace_back(id, it->second.job_id);
    }
    to_cancel_.clear();
  }
  for (const auto& [run_id, job_id] : jobs) {
    try {
      client_.cancel(job_id);
      log(run_text(run_id) + " cancelled: scancel " + job_id);
    } catch (const SlurmError& e) {
      log(run_text(run_id) + ": " + e.what());
    }
  }
}

void SlurmExecutor::submit_pending() {
  std::set<std::int64_t> ids;
  {
    std::lock_guard lock(mutex_);
    ids.swap(to_submit_);
  }
  for (const std::int64_t id : ids) {
    try {
      submit(id);
    } catch (const std::exception& e) {
      // A store error: keep the run for the next round rather than lose it.
      log(run_text(id) + ": cannot submit now: " + e.what());
      std::lock_guard lock(mutex_);
      retry_submit_.insert(id);
    }
  }
}

void SlurmExecutor::submit(std::int64_t run_id) {
  const auto run = store_.get_run(run_id);
  if (!run || run->state != RunState::kQueued) return;
  std::string stale_job;
  {
    std::lock_guard lock(mutex_);
    if (auto it = tracked_.find(run_id); it != tracked_.end()) {
      Tracked& t = it->second;
      const bool alive = t.last.phase == JobPhase::kWaiting || t.last.phase == JobPhase::kActive ||
                         t.last.job_id.empty();                    // not polled yet: assume alive
      if (alive && run->attempts <= t.attempts_at_submit) return;  // its job will start it
      if (alive) {
        // Queued again while its job lives: wait for the job's end state (a TIMEOUT or an
        // administrator's CANCELLED fails the run; see decide), but not forever.
        const auto now = std::chrono::steady_clock::now();
        if (!t.requeued_since) t.requeued_since = now;
        if (now - *t.requeued_since < kStaleJobGrace) {
          retry_submit_.insert(run_id);
          return;
        }
        stale_job = t.job_id;  // its worker lost the lease but the job lives on
      }
    }
  }
  if (!stale_job.empty()) {
    try {
      client_.cancel(stale_job);
      log(run_text(run_id) + " was queued again: scancel of its earlier job " + stale_job);
    } catch (const SlurmError& e) {
      log(run_text(run_id) + ": " + e.what());
    }
  }
  JobRequest request;
  request.partition = options_.partition;
  request.account = options_.account;
  request.time_limit = options_.time_limit;
  request.cpus = options_.cpus;
  int tasks = 1;
  try {
    if (options_.tasks_of_run) tasks = options_.tasks_of_run(*run);
  } catch (const std::exception& e) {
    log(run_text(run_id) + ": its MPI tasks cannot be read from its spec (" + e.what() +
        "): one task");
  }
  if (tasks > 1) {
    if (node_cpus_ > 0 && tasks > node_cpus_) {
      // A job asking for more CPUs than any node has pends forever.
      notify(store_.fail_active(run_id, "solver.ranks = " + std::to_string(tasks) +
                                            ": partition '" + options_.partition +
                                            "' offers at most " + std::to_string(node_cpus_) +
                                            " CPUs on one node, and a tank run is one job on "
                                            "one node; allowed 1 to " +
                                            std::to_string(node_cpus_)));
      return;
    }
    request.tasks = tasks;
    request.cpus = 1;
  }
  request.job_name = "basintwin-run-" + std::to_string(run_id);
  request.output = options_.data_dir / "logs" / "slurm-%j.out";
  request.work_dir = options_.data_dir;
  request.command = {options_.worker_binary.string(), "worker", "--server",
                     options_.worker_server,          "--run",  std::to_string(run_id)};
  if (!options_.worker_token_file.empty()) {
    request.command.push_back("--token-file");
    request.command.push_back(options_.worker_token_file.string());
  }
  if (!options_.worker_tls_ca_file.empty()) {
    request.command.push_back("--tls-ca");
    request.command.push_back(options_.worker_tls_ca_file.string());
  }
  std::string job_id;
  try {
    job_id = client_.submit(request);
  } catch (const SlurmError& e) {
    int failures = 0;
    {
      std::lock_guard lock(mutex_);
      failures = ++submit_failures_[run_id];
      if (failures < options_.max_submit_failures) retry_submit_.insert(run_id);
    }
    log(run_text(run_id) + ": sbatch failed (" + std::to_string(failures) + " of " +
        std::to_string(options_.max_submit_failures) + "): " + e.what());
    if (failures >= options_.max_submit_failures) {
      notify(store_.fail_active(run_id, std::string("Slurm refused the job: ") + e.what()));
      std::lock_guard lock(mutex_);
      submit_failures_.erase(run_id);
    }
    return;
  }
  const auto submitted = store_.set_executor_job(run_id, job_id);
  {
    std::lock_guard lock(mutex_);
    Tracked t;
    t.job_id = job_id;
    t.attempts_at_submit = run->attempts;
    tracked_[run_id] = t;
    submit_failures_.erase(run_id);
  }
  log(run_text(run_id) + " -> Slurm job " + job_id + " (partition " + options_.partition +
      (tasks > 1 ? ", " + std::to_string(tasks) + " tasks" : std::string()) + ", output " +
      output_file(job_id).string() + ")");
  notify(submitted);
}

void SlurmExecutor::poll() {
  std::vector<std::string> ids;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [run_id, t] : tracked_) ids.push_back(t.job_id);
  }
  if (ids.empty()) return;
  std::map<std::string, JobStatus> jobs;
  try {
    jobs = client_.query(ids);
  } catch (const SlurmError& e) {
    log(std::string("cannot follow the jobs now: ") + e.what());
    return;
  }
  std::vector<std::int64_t> runs;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [run_id, t] : tracked_) runs.push_back(run_id);
  }
  for (const std::int64_t run_id : runs) {
    Tracked tracked;
    {
      std::lock_guard lock(mutex_);
      auto it = tracked_.find(run_id);
      if (it == tracked_.end()) continue;
      tracked = it->second;
    }
    const auto found = jobs.find(tracked.job_id);
    if (found == jobs.end()) continue;  // submitted after the query
    JobStatus job = found->second;
    const bool ended = job.phase == JobPhase::kCompleted || job.phase == JobPhase::kEnded;
    if (ended && !tracked.exit_code_read) {
      try {
        const JobStatus shown = client_.show(job.job_id);
        if (shown.phase != JobPhase::kGone) job.exit_code = shown.exit_code;
      } catch (const SlurmError& e) {
        log(e.what());
      }
      tracked.exit_code_read = true;
    } else if (ended) {
      job.exit_code = tracked.last.exit_code;
    }
    bool drop = false;
    handle(run_id, tracked, job, drop);
    tracked.last = job;
    std::lock_guard lock(mutex_);
    auto it = tracked_.find(run_id);
    if (it == tracked_.end() || it->second.job_id != tracked.job_id)
      continue;  // replaced meanwhile
    if (drop) {
      tracked_.erase(it);
      cancelled_.erase(run_id);
    } else {
      it->second = tracked;
    }
  }
}

void SlurmExecutor::handle(std::int64_t run_id, Tracked& tracked, const JobStatus& job,
                           bool& drop) {
  const auto run = store_.get_run(run_id);
  if (!run) {
    drop = true;
    return;
  }
  RunSide side = RunSide::kQueued;
  if (is_terminal(run->state)) {
    side = RunSide::kFinished;
  } else if (run->state == RunState::kRunning) {
    side = RunSide::kRunning;
  } else if (run->attempts > tracked.attempts_at_submit) {
    side = RunSide::kRequeued;
  }
  const bool alive = job.phase == JobPhase::kWaiting || job.phase == JobPhase::kActive;
  if (job.phase != tracked.last.phase || job.state != tracked.last.state) {
    log(run_text(run_id) + ": " + describe(job));
  }
  if (side == RunSide::kFinished) {
    drop = !alive;
    return;
  }
  bool cancel_requested = false;
  {
    std::lock_guard lock(mutex_);
    cancel_requested = cancelled_.count(run_id) != 0;
  }
  const RunDecision decision = decide(job, side, cancel_requested);
  const std::string where = "; job output: " + output_file(job.job_id).string();
  switch (decision.action) {
    case RunAction::kNone:
      return;
    case RunAction::kFail: {
      // QUEUED or RUNNING: the job that was to run it, or ran it, has ended; a lease its worker
      // may still hold is refused from now on.
      const auto stored = store_.fail_active(run_id, decision.message + where);
      log(run_text(run_id) + (stored ? " FAILED: " : " (changed meanwhile): ") + decision.message);
      notify(stored);
      drop = true;
      return;
    }
    case RunAction::kCancelled:
      notify(store_.cancel_run(run_id));
      drop = true;
      return;
    case RunAction::kAwaitLease:
      if (!tracked.lost_logged) log(run_text(run_id) + ": " + decision.message);
      tracked.lost_logged = true;
      return;
    case RunAction::kResubmit: {
      log(run_text(run_id) + ": " + decision.message + ": submitting a new job");
      std::lock_guard lock(mutex_);
      to_submit_.insert(run_id);
      return;
    }
  }
}

}  // namespace basintwin::server::slurm
