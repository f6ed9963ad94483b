// A small client of the Slurm command-line tools: sbatch --parsable to submit, squeue and
// scontrol show job to follow jobs (no accounting database, so no sacct), scancel to cancel,
// scontrol show partition and sinfo to check a partition. Every command runs from an
// argument vector (server/slurm/command.hpp) with a timeout; a failing command throws
// SlurmError whose message names the command and carries its stderr.
//
// The parse_* functions take the tools' text output and are tested on outputs captured from
// Slurm 22.05 (server/slurm/slurm_client_test.cpp).
#pragma once

#include <chrono>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "server/slurm/job_state.hpp"

namespace basintwin::server::slurm {

class SlurmError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SlurmCommands {
  // The tools, looked up on PATH unless given with a '/'.
  std::string sbatch = "sbatch";
  std::string squeue = "squeue";
  std::string scontrol = "scontrol";
  std::string scancel = "scancel";
  std::string sinfo = "sinfo";
  // Wall-time limit of one command (slurmctld may be slow to answer on a busy cluster).
  std::chrono::milliseconds timeout{std::chrono::seconds(30)};
};

// One batch job. The command runs on the compute node as an argument vector: the batch script
// is a fixed two-line `exec "$@"` and the arguments follow it on sbatch's command line, so no
// value is ever parsed by a shell.
struct JobRequest {
  std::string partition;                // --partition; required
  std::string account = {};             // --account, when not empty
  std::string time_limit = {};          // --time (Slurm's syntax, validated by parse_time_limit)
  int cpus = 1;                         // --cpus-per-task, >= 1 (one node)
  int tasks = 1;                        // --ntasks, >= 1: an MPI job's ranks (a tank run's)
  std::string job_name = {};            // --job-name, when not empty
  std::filesystem::path output = {};    // --output (stdout and stderr; %j = job id)
  std::filesystem::path work_dir = {};  // --chdir, when not empty
  bool hold = false;                    // --hold: submitted held (scontrol release starts it)
  std::vector<std::string> command;     // what the job runs; required
};

// A partition as scontrol show partition reports it.
struct PartitionInfo {
  std::string name;
  std::string state;  // UP, DOWN, DRAIN, INACTIVE
  int total_cpus = 0;
  int total_nodes = 0;
  std::optional<int> max_cpus_per_node;       // none: UNLIMITED
  std::optional<long long> max_time_seconds;  // none: UNLIMITED / INFINITE
  std::string max_time_text;                  // as Slurm printed it
};

// The job id in sbatch --parsable output ("123" or "123;cluster"). Throws SlurmError.
std::string parse_sbatch_parsable(std::string_view out);
// Lines of squeue -h -o '%i|%T|%r'.
std::vector<JobStatus> parse_squeue(std::string_view out);
// scontrol show job -o JOBID (one line of Key=Value fields). Throws SlurmError when it has no
// JobId or JobState.
JobStatus parse_scontrol_job(std::string_view out);
// scontrol show partition -o NAME. Throws SlurmError when it names no partition.
PartitionInfo parse_scontrol_partition(std::string_view out);
// sinfo -h -p P -o %c (CPUs per node, one line per group of nodes): the largest, or 0.
int parse_sinfo_max_cpus(std::string_view out);
// Slurm time syntax (minutes, minutes:seconds, hours:minutes:seconds, days-hours,
// days-hours:minutes, days-hours:minutes:seconds) in seconds; nullopt for UNLIMITED or
// INFINITE. Throws std::invalid_argument saying what is allowed.
std::optional<long long> parse_time_limit(std::string_view text);

class SlurmClient {
 public:
  explicit SlurmClient(SlurmCommands commands = {});

  // sbatch --parsable; returns the job id.
  std::string submit(const JobRequest& request) const;
  // squeue for these jobs (any state). Every id asked for is in the answer: jobs Slurm no
  // longer knows (purged MinJobAge after they ended, or never submitted) come back with
  // phase kGone. Throws SlurmError when squeue itself fails (slurmctld unreachable, say):
  // then nothing is known, which is not the same as gone.
  std::map<std::string, JobStatus> query(const std::vector<std::string>& job_ids) const;
  // scontrol show job: the state with the exit code; phase kGone when Slurm no longer knows it.
  JobStatus show(const std::string& job_id) const;
  // scancel (signal empty) or scancel --full --signal=SIGNAL (the batch shell and every step).
  // A job that already ended is not an error.
  void cancel(const std::string& job_id, const std::string& signal = {}) const;
  // scontrol hold / release.
  void hold(const std::string& job_id) const;
  void release(const std::string& job_id) const;
  // scontrol show partition plus sinfo's CPUs per node. Throws SlurmError naming the partition
  // when Slurm does not know it.
  PartitionInfo partition(const std::string& name) const;
  int max_cpus_per_node(const std::string& partition) const;

  const SlurmCommands& commands() const { return commands_; }

 private:
  std::string run(const std::vector<std::string>& argv, const std::string& stdin_data = {}) const;
  SlurmCommands commands_;
};

}  // namespace basintwin::server::slurm
