#include "server/slurm/job_state.hpp"

#include <array>
#include <utility>

namespace basintwin::server::slurm {
namespace {

struct StateName {
  std::string_view name;
  std::string_view code;
  JobPhase phase;
};

// Slurm 22.05's job states (slurm.h job_states and job_state_flags as squeue prints them).
constexpr std::array<StateName, 24> kStates{{
    {"PENDING", "PD", JobPhase::kWaiting},       {"REQUEUED", "RQ", JobPhase::kWaiting},
    {"REQUEUE_HOLD", "RH", JobPhase::kWaiting},  {"REQUEUE_FED", "RF", JobPhase::kWaiting},
    {"RESV_DEL_HOLD", "RD", JobPhase::kWaiting}, {"RUNNING", "R", JobPhase::kActive},
    {"CONFIGURING", "CF", JobPhase::kActive},    {"COMPLETING", "CG", JobPhase::kActive},
    {"SUSPENDED", "S", JobPhase::kActive},       {"STOPPED", "ST", JobPhase::kActive},
    {"SIGNALING", "SI", JobPhase::kActive},      {"STAGE_OUT", "SO", JobPhase::kActive},
    {"RESIZING", "RS", JobPhase::kActive},       {"COMPLETED", "CD", JobPhase::kCompleted},
    {"FAILED", "F", JobPhase::kEnded},           {"CANCELLED", "CA", JobPhase::kEnded},
    {"TIMEOUT", "TO", JobPhase::kEnded},         {"NODE_FAIL", "NF", JobPhase::kEnded},
    {"OUT_OF_MEMORY", "OOM", JobPhase::kEnded},  {"PREEMPTED", "PR", JobPhase::kEnded},
    {"BOOT_FAIL", "BF", JobPhase::kEnded},       {"DEADLINE", "DL", JobPhase::kEnded},
    {"REVOKED", "RV", JobPhase::kEnded},         {"SPECIAL_EXIT", "SE", JobPhase::kEnded},
}};

std::string_view base_state(std::string_view state) {
  // "CANCELLED by 0" (scontrol), "RUNNING+" or "COMPLETING+" style suffixes.
  const auto end = state.find_first_of(" +");
  if (end != std::string_view::npos) state = state.substr(0, end);
  return state;
}

// States in which the job stopped for a reason a new attempt would meet again.
bool final_for_run(std::string_view state) {
  return state == "TIMEOUT" || state == "OUT_OF_MEMORY" || state == "DEADLINE" ||
         state == "CANCELLED";
}

}  // namespace

const char* to_string(JobPhase phase) {
  switch (phase) {
    case JobPhase::kWaiting:
      return "waiting";
    case JobPhase::kActive:
      return "active";
    case JobPhase::kCompleted:
      return "completed";
    case JobPhase::kEnded:
      return "ended";
    case JobPhase::kGone:
      return "gone";
  }
  return "?";
}

JobPhase phase_of_state(std::string_view state) {
  const std::string_view base = base_state(state);
  if (base.empty()) return JobPhase::kGone;
  for (const auto& s : kStates) {
    if (base == s.name || base == s.code) return s.phase;
  }
  return JobPhase::kActive;
}

std::string describe(const JobStatus& job) {
  std::string text = "Slurm job " + job.job_id + " ";
  if (job.phase == JobPhase::kGone) return text + "is no longer known to Slurm";
  text += job.state;
  std::string details;
  if (!job.reason.empty() && job.reason != "None") details = "reason " + job.reason;
  if (!job.exit_code.empty()) {
    if (!details.empty()) details += ", ";
    details += "exit code " + job.exit_code;
  }
  if (!details.empty()) text += " (" + details + ")";
  return text;
}

RunDecision decide(const JobStatus& job, RunSide run, bool cancel_requested) {
  const bool alive = job.phase == JobPhase::kWaiting || job.phase == JobPhase::kActive;
  if (alive || run == RunSide::kFinished) return {};
  if (cancel_requested) return {RunAction::kCancelled, "cancelled; " + describe(job)};
  if (run == RunSide::kRequeued) {
    // The worker gave its lease back (it was stopped by SIGTERM) or lost it. A limit or an
    // administrator's cancel would stop a new job the same way: FAILED; else a new job.
    if (job.phase == JobPhase::kEnded && final_for_run(base_state(job.state))) {
      return {RunAction::kFail, describe(job) + " while its worker ran the run"};
    }
    return {RunAction::kResubmit, describe(job) + " after its run was queued again"};
  }
  if (job.phase == JobPhase::kGone) {
    if (run == RunSide::kRunning) {
      return {RunAction::kAwaitLease, describe(job) + "; the run's lease decides"};
    }
    return {RunAction::kResubmit, describe(job) + " and its run never started"};
  }
  if (run == RunSide::kQueued) {
    return {RunAction::kFail, describe(job) + " before its worker started the run"};
  }
  // The job ended while its worker held the run.
  if (job.phase == JobPhase::kCompleted) {
    return {RunAction::kFail, describe(job) +
                                  " but its run had not finished (the worker exited 0 "
                                  "without completing it)"};
  }
  const std::string_view state = base_state(job.state);
  if (final_for_run(state)) {
    return {RunAction::kFail, describe(job) + " while its worker ran the run"};
  }
  return {RunAction::kAwaitLease,
          describe(job) +
              " while its worker ran the run: the worker is lost; the run's lease "
              "expires and the run is retried"};
}

}  // namespace basintwin::server::slurm
