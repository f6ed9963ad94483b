// The `slurm` run backend (`serve --executor slurm`, docs/slurm.md): every QUEUED run becomes
// one Slurm batch job running `basintwin-server worker --server ADDR --run ID` (this binary),
// which leases that run over gRPC, runs the engine on the compute node and uploads the result;
// the store then holds it exactly as a local run's. The job id is stored with the run
// (runs.executor_job) and the job's output goes to DATA_DIR/logs/slurm-JOBID.out.
//
// One thread does all the talking to Slurm, so enqueue and request_cancel never block: it
// submits queued runs, cancels, and every poll interval asks squeue about the jobs it follows
// and maps their states onto the runs (server/slurm/job_state.hpp has the mapping). A run
// whose lease expired comes back through enqueue and gets a new job. After a restart,
// recover() re-attaches to the jobs the store names instead of submitting them again, and
// submits only runs that have no live job.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "server/core/run_executor.hpp"
#include "server/slurm/slurm_client.hpp"
#include "server/storage/store.hpp"

namespace basintwin::server::slurm {

struct SlurmExecutorOptions {
  // The partition every job is submitted to (--slurm-partition); must exist.
  std::string partition;
  // --account, when not empty (--slurm-account).
  std::string account = {};
  // --time for every job in Slurm's syntax (--slurm-time); empty: the partition's default.
  std::string time_limit = {};
  // CPUs per job (--slurm-cpus), in [1, the largest node's CPUs in the partition].
  int cpus = 1;
  // The gRPC address the workers dial (--slurm-worker-server; default: the server's own).
  std::string worker_server;
  // The worker binary (this executable) and its credentials, passed on its command line.
  std::filesystem::path worker_binary;
  std::filesystem::path worker_token_file = {};
  std::filesystem::path worker_tls_ca_file = {};
  // The data directory: job output goes to DATA_DIR/logs/slurm-JOBID.out and jobs start there.
  std::filesystem::path data_dir;
  // How often squeue is asked about the jobs followed.
  std::chrono::milliseconds poll_interval{std::chrono::seconds(1)};
  // Times sbatch may fail for one run (Slurm unreachable, say) before the run is FAILED
  // with sbatch's message.
  int max_submit_failures = 5;
  SlurmCommands commands = {};
  // The MPI tasks a run's job needs: a tank run's `solver.ranks` (docs/cfd.md), read from its
  // spec by the composition root. More than one makes the job `--ntasks N --cpus-per-task 1`
  // on one node (the worker starts the solver with mpirun on it); empty or 1: one task with
  // `cpus` CPUs.
  std::function<int(const RunRecord&)> tasks_of_run = {};
};

// Checks the options against Slurm (the partition exists; cpus and time limit fit it) and
// throws std::invalid_argument naming the option, its value and what is allowed. Returns the
// most CPUs a job may ask for on one node of the partition (0: Slurm did not say).
int validate(const SlurmExecutorOptions& options, const SlurmClient& client);

class SlurmExecutor final : public RunExecutor {
 public:
  // Validates the options (see validate) and creates DATA_DIR/logs.
  SlurmExecutor(Store& store, SlurmExecutorOptions options, RunListener listener);
  ~SlurmExecutor() override;
  SlurmExecutor(const SlurmExecutor&) = delete;
  SlurmExecutor& operator=(const SlurmExecutor&) = delete;

  // Requeues runs an earlier local executor left RUNNING; re-attaches to the jobs stored with
  // active runs; submits QUEUED runs with no live job; starts the Slurm thread.
  int recover() override;
  void enqueue(std::int64_t run_id) override;
  // scancel of the run's job, pending or running; false when no job of it is followed.
  bool request_cancel(std::int64_t run_id) override;
  // Stops the Slurm thread. Jobs stay in Slurm: their workers hold leases and report to the
  // next server process, which re-attaches to them.
  void shutdown(std::chrono::milliseconds grace) override;
  // Runs with a job followed here.
  int running_count() const override;

  // The job output file of a job id (DATA_DIR/logs/slurm-JOBID.out).
  std::filesystem::path output_file(const std::string& job_id) const;

  // How many times the Slurm thread has been through its loop (cancels, pending
  // submissions, and squeue when a poll is due). A pass that ends after a call to enqueue
  // started later than it when the count has grown by two: tests wait on this instead of
  // sleeping to show that an enqueue submitted nothing.
  std::uint64_t loop_passes() const { return loop_passes_; }

 private:
  struct Tracked {
    std::string job_id;
    // The run's attempts when the job was submitted (or re-attached): more attempts later
    // means this job's worker started the run.
    int attempts_at_submit = 0;
    bool exit_code_read = false;
    bool lost_logged = false;
    JobStatus last;
    // When the run was first found QUEUED again while this job had not been seen to end (its
    // worker gave the run back on SIGTERM, or lost its lease): the job's end state decides
    // what happens next, unless it stays alive past kStaleJobGrace.
    std::optional<std::chrono::steady_clock::time_point> requeued_since;
  };
  // How long a job whose run was queued again may stay alive before it is cancelled as stale
  // and the run gets a new job.
  static constexpr std::chrono::seconds kStaleJobGrace{10};

  void loop();
  void submit_pending();
  void submit(std::int64_t run_id);
  void process_cancels();
  void poll();
  void handle(std::int64_t run_id, Tracked& tracked, const JobStatus& job, bool& drop);
  void notify(const std::optional<RunRecord>& run);

  Store& store_;
  SlurmExecutorOptions options_;
  RunListener listener_;
  SlurmClient client_;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  std::set<std::int64_t> to_submit_;
  std::set<std::int64_t> retry_submit_;  // failed submissions, tried again at the next poll
  std::set<std::int64_t> to_cancel_;
  std::set<std::int64_t> cancelled_;         // runs cancelled here, until their job is dropped
  std::map<std::int64_t, Tracked> tracked_;  // run id -> its current job
  std::map<std::int64_t, int> submit_failures_;
  int node_cpus_ = 0;  // validate's answer: the most CPUs one job may take (0: unknown)
  std::atomic<bool> started_{false};
  std::atomic<std::uint64_t> loop_passes_{0};
  std::thread thread_;
};

}  // namespace basintwin::server::slurm
