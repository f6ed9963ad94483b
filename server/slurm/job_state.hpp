// What a Slurm job's state means for the BasinTwin run it carries. Slurm 22.05's job states
// (squeue's %T, scontrol's JobState) fall into: not started yet, alive, ended well, ended
// otherwise; plus "gone" when Slurm no longer knows the job (finished jobs are purged
// MinJobAge seconds after they end; there is no accounting database to ask).
//
// decide() is the whole mapping from (job, run) to what the Slurm executor does with the run;
// docs/slurm.md has it as a table. In short:
// - a job that has not ended: nothing (the worker it runs owns the run through its lease);
// - the run already finished (the worker stored its result or its failure): nothing;
// - the run was cancelled here: the run ends CANCELLED;
// - the job ended and the run was never started by its worker (still QUEUED, no new attempt):
//   the run FAILED with the Slurm state, reason and exit code;
// - the job ended while its worker held the run: for TIMEOUT, OUT_OF_MEMORY, DEADLINE and a
//   CANCELLED the server did not ask for, the run FAILED with them (a retry would meet the same
//   limit or the same administrator); for FAILED, NODE_FAIL, BOOT_FAIL, PREEMPTED and the
//   rest, the worker was lost: the run's lease expires and the run is retried (bounded
//   attempts), as for any lost worker; COMPLETED without a finished run is FAILED saying so;
// - the run is QUEUED again after a lost (or given back) lease, or Slurm lost the job: a new
//   job; but TIMEOUT, OUT_OF_MEMORY, DEADLINE and CANCELLED make it FAILED as above.
#pragma once

#include <string>
#include <string_view>

namespace basintwin::server::slurm {

enum class JobPhase {
  kWaiting,    // PENDING, REQUEUED, REQUEUE_HOLD, REQUEUE_FED, RESV_DEL_HOLD: not started
  kActive,     // RUNNING, CONFIGURING, COMPLETING, SUSPENDED, STOPPED, SIGNALING, STAGE_OUT,
               // RESIZING, and any state this build does not know (never ended by guess)
  kCompleted,  // COMPLETED: the batch script exited 0
  kEnded,      // FAILED, CANCELLED, TIMEOUT, NODE_FAIL, OUT_OF_MEMORY, PREEMPTED, BOOT_FAIL,
               // DEADLINE, REVOKED, SPECIAL_EXIT: ended otherwise
  kGone,       // Slurm does not know the job (any more)
};

const char* to_string(JobPhase phase);

// The phase of a Slurm state name; accepts squeue's long names and the short codes (PD, R,
// CG, CD, F, CA, TO, NF, OOM, PR, BF, DL, ...). Flags Slurm sometimes appends ("CANCELLED by
// 0", "RUNNING+") are ignored.
JobPhase phase_of_state(std::string_view state);

struct JobStatus {
  std::string job_id;
  std::string state;           // Slurm's state name, e.g. "FAILED"; empty when gone
  std::string reason;          // Slurm's reason, e.g. "NonZeroExitCode"; "None" when none
  std::string exit_code = {};  // "exit:signal" from scontrol ("3:0", "0:9"); empty if not read
  JobPhase phase = JobPhase::kGone;
};

// "Slurm job 12 FAILED (reason NonZeroExitCode, exit code 3:0)": for run errors and logs.
std::string describe(const JobStatus& job);

// The run as the executor sees it when a job changes.
enum class RunSide {
  kQueued,    // QUEUED, and not started by this job's worker (no attempt since submission)
  kRequeued,  // QUEUED again after this job's worker had started it (its lease expired)
  kRunning,   // RUNNING under a worker's lease
  kFinished,  // SUCCEEDED, FAILED or CANCELLED
};

enum class RunAction {
  kNone,        // nothing to do (yet)
  kFail,        // store the run FAILED with the message
  kCancelled,   // store the run CANCELLED (the server asked for it)
  kAwaitLease,  // the worker was lost: its lease expires and the run is retried (log message)
  kResubmit,    // the run needs a new job
};

struct RunDecision {
  RunAction action = RunAction::kNone;
  std::string message = {};
};

RunDecision decide(const JobStatus& job, RunSide run, bool cancel_requested);

}  // namespace basintwin::server::slurm
