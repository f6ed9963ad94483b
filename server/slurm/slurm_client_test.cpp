// Parsing and state mapping of the Slurm client, on outputs captured from the real Slurm
// 22.05.8 brought up by scripts/slurm-local on the development machine (2026-12-13): jobs
// that completed, exited 3, were cancelled pending and running, timed out, and killed
// themselves with SIGKILL. Plus run_command on real child processes.
#include <gtest/gtest.h>

#include <chrono>

#include "server/slurm/command.hpp"
#include "server/slurm/job_state.hpp"
#include "server/slurm/slurm_client.hpp"

namespace basintwin::server::slurm {
namespace {

// squeue --noheader --states=all --format='%i|%T|%r' (captured).
constexpr const char* kSqueue =
    "3|CANCELLED|None\n"
    "4|CANCELLED|Resources\n"
    "7|CANCELLED|None\n"
    "1|COMPLETED|None\n"
    "8|COMPLETED|None\n"
    "2|FAILED|NonZeroExitCode\n"
    "6|FAILED|JobLaunchFailure\n"
    "5|TIMEOUT|TimeLimit\n"
    "9|PENDING|Resources\n"
    "10|PENDING|Priority\n"
    "11|PENDING|JobHeldUser\n"
    "12|RUNNING|None\n";

// scontrol --oneliner show job 2 (captured: `exit 3`).
constexpr const char* kScontrolFailed =
    "JobId=2 JobName=wrap UserId=root(0) GroupId=root(0) MCS_label=N/A Priority=4294901758 Nice=0 "
    "Account=(null) QOS=(null) JobState=FAILED Reason=NonZeroExitCode Dependency=(null) Requeue=1 "
    "Restarts=0 BatchFlag=1 Reboot=0 ExitCode=3:0 RunTime=00:00:00 TimeLimit=UNLIMITED TimeMin=N/A "
    "SubmitTime=2026-12-13T13:09:07 EligibleTime=2026-12-13T13:09:07 "
    "AccrueTime=2026-12-13T13:09:07 "
    "StartTime=2026-12-13T13:09:07 EndTime=2026-12-13T13:09:07 Deadline=N/A SuspendTime=None "
    "SecsPreSuspend=0 LastSchedEval=2026-12-13T13:09:07 Scheduler=Main Partition=basintwin "
    "AllocNode:Sid=localhost:18580 ReqNodeList=(null) ExcNodeList=(null) NodeList=vm BatchHost=vm "
    "NumNodes=1 NumCPUs=1 NumTasks=1 CPUs/Task=1 ReqB:S:C:T=0:0:*:* TRES=cpu=1,node=1,billing=1 "
    "Socks/Node=* NtasksPerN:B:S:C=0:0:*:* CoreSpec=* MinCPUsNode=1 MinMemoryNode=0 "
    "MinTmpDiskNode=0 "
    "Features=(null) DelayBoot=00:00:00 OverSubscribe=OK Contiguous=0 Licenses=(null) "
    "Network=(null) "
    "Command=(null) WorkDir=/tmp/slcap StdErr=/tmp/slcap/slurm-2.out StdIn=/dev/null "
    "StdOut=/tmp/slcap/slurm-2.out Power= \n";

// scontrol --oneliner show job 6, abridged to its first fields (captured: `kill -9 $$`).
constexpr const char* kScontrolKilled =
    "JobId=6 JobName=wrap UserId=root(0) GroupId=root(0) MCS_label=N/A Priority=4294901754 Nice=0 "
    "Account=(null) QOS=(null) JobState=FAILED Reason=JobLaunchFailure Dependency=(null) Requeue=1 "
    "Restarts=0 BatchFlag=1 Reboot=0 ExitCode=0:9 RunTime=00:00:00 TimeLimit=UNLIMITED\n";

// scontrol --oneliner show partition basintwin (captured).
constexpr const char* kPartition =
    "PartitionName=basintwin AllowGroups=ALL AllowAccounts=ALL AllowQos=ALL AllocNodes=ALL "
    "Default=YES QoS=N/A DefaultTime=NONE DisableRootJobs=NO ExclusiveUser=NO GraceTime=0 "
    "Hidden=NO "
    "MaxNodes=UNLIMITED MaxTime=UNLIMITED MinNodes=0 LLN=NO MaxCPUsPerNode=UNLIMITED Nodes=vm "
    "PriorityJobFactor=1 PriorityTier=1 RootOnly=NO ReqResv=NO OverSubscribe=NO OverTimeLimit=NONE "
    "PreemptMode=OFF State=UP TotalCPUs=2 TotalNodes=1 SelectTypeParameters=NONE "
    "JobDefaults=(null) "
    "DefMemPerNode=UNLIMITED MaxMemPerNode=UNLIMITED TRES=cpu=2,mem=24105M,node=1,billing=2\n";

TEST(SlurmParse, SbatchParsable) {
  EXPECT_EQ(parse_sbatch_parsable("1\n"), "1");
  EXPECT_EQ(parse_sbatch_parsable("4242;cluster-a\n"), "4242");
  // Warnings before the id (sbatch prints some on stdout with --parsable).
  EXPECT_EQ(parse_sbatch_parsable("sbatch: warning: x\n77\n"), "77");
  EXPECT_THROW(parse_sbatch_parsable(""), SlurmError);
  EXPECT_THROW(parse_sbatch_parsable("Submitted batch job 5\n"), SlurmError);
}

TEST(SlurmParse, SqueueStatesAndReasons) {
  const auto jobs = parse_squeue(kSqueue);
  ASSERT_EQ(jobs.size(), 12u);
  EXPECT_EQ(jobs[0].job_id, "3");
  EXPECT_EQ(jobs[0].state, "CANCELLED");
  EXPECT_EQ(jobs[0].phase, JobPhase::kEnded);
  EXPECT_EQ(jobs[3].phase, JobPhase::kCompleted);
  EXPECT_EQ(jobs[5].reason, "NonZeroExitCode");
  EXPECT_EQ(jobs[7].state, "TIMEOUT");
  EXPECT_EQ(jobs[7].reason, "TimeLimit");
  EXPECT_EQ(jobs[7].phase, JobPhase::kEnded);
  EXPECT_EQ(jobs[8].phase, JobPhase::kWaiting);
  EXPECT_EQ(jobs[10].reason, "JobHeldUser");
  EXPECT_EQ(jobs[11].phase, JobPhase::kActive);
  EXPECT_TRUE(parse_squeue("").empty());
  EXPECT_THROW(parse_squeue("slurm_load_jobs error: Unable to contact slurm controller\n"),
               SlurmError);
}

TEST(SlurmParse, ScontrolJob) {
  const JobStatus failed = parse_scontrol_job(kScontrolFailed);
  EXPECT_EQ(failed.job_id, "2");
  EXPECT_EQ(failed.state, "FAILED");
  EXPECT_EQ(failed.reason, "NonZeroExitCode");
  EXPECT_EQ(failed.exit_code, "3:0");
  EXPECT_EQ(failed.phase, JobPhase::kEnded);
  EXPECT_EQ(describe(failed), "Slurm job 2 FAILED (reason NonZeroExitCode, exit code 3:0)");
  const JobStatus killed = parse_scontrol_job(kScontrolKilled);
  EXPECT_EQ(killed.exit_code, "0:9");
  EXPECT_EQ(killed.reason, "JobLaunchFailure");
  EXPECT_THROW(parse_scontrol_job("slurm_load_jobs error: Invalid job id specified"), SlurmError);
}

TEST(SlurmParse, Partition) {
  const PartitionInfo p = parse_scontrol_partition(kPartition);
  EXPECT_EQ(p.name, "basintwin");
  EXPECT_EQ(p.state, "UP");
  EXPECT_EQ(p.total_cpus, 2);
  EXPECT_EQ(p.total_nodes, 1);
  EXPECT_FALSE(p.max_cpus_per_node.has_value());
  EXPECT_FALSE(p.max_time_seconds.has_value());
  EXPECT_EQ(p.max_time_text, "UNLIMITED");
  const PartitionInfo limited = parse_scontrol_partition(
      "PartitionName=short MaxTime=01:00:00 MaxCPUsPerNode=8 State=DRAIN TotalCPUs=64 "
      "TotalNodes=4");
  EXPECT_EQ(limited.max_time_seconds, 3600);
  EXPECT_EQ(limited.max_cpus_per_node, 8);
  EXPECT_EQ(limited.state, "DRAIN");
  EXPECT_THROW(parse_scontrol_partition("Partition nope not found"), SlurmError);
}

TEST(SlurmParse, SinfoCpus) {
  EXPECT_EQ(parse_sinfo_max_cpus("2\n"), 2);  // captured
  EXPECT_EQ(parse_sinfo_max_cpus("48\n128\n64+\n"), 128);
  EXPECT_EQ(parse_sinfo_max_cpus(""), 0);
}

TEST(SlurmParse, TimeLimits) {
  EXPECT_EQ(parse_time_limit("30"), 1800);
  EXPECT_EQ(parse_time_limit("10:30"), 630);
  EXPECT_EQ(parse_time_limit("2:00:00"), 7200);
  EXPECT_EQ(parse_time_limit("1-0"), 86400);
  EXPECT_EQ(parse_time_limit("1-2:30"), 86400 + 2 * 3600 + 1800);
  EXPECT_EQ(parse_time_limit("0-0:0:5"), 5);
  EXPECT_FALSE(parse_time_limit("UNLIMITED").has_value());
  EXPECT_FALSE(parse_time_limit("INFINITE").has_value());
  EXPECT_EQ(parse_time_limit(" 5 "), 300);  // surrounding blanks are ignored
  for (const char* bad : {"", "abc", "1:2:3:4", "-5", "1-", "0", "1h", "1-2:3:4:5"}) {
    EXPECT_THROW(parse_time_limit(bad), std::invalid_argument) << bad;
  }
  try {
    parse_time_limit("1h");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'1h'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("HOURS:MINUTES:SECONDS"), std::string::npos);
  }
}

TEST(SlurmStates, EveryStateHasItsPhase) {
  for (const char* s :
       {"PENDING", "PD", "REQUEUED", "REQUEUE_HOLD", "REQUEUE_FED", "RESV_DEL_HOLD"}) {
    EXPECT_EQ(phase_of_state(s), JobPhase::kWaiting) << s;
  }
  for (const char* s : {"RUNNING", "R", "CONFIGURING", "COMPLETING", "CG", "SUSPENDED", "STOPPED",
                        "SIGNALING", "STAGE_OUT", "RESIZING", "RUNNING+", "SOMETHING_NEW"}) {
    EXPECT_EQ(phase_of_state(s), JobPhase::kActive) << s;
  }
  EXPECT_EQ(phase_of_state("COMPLETED"), JobPhase::kCompleted);
  EXPECT_EQ(phase_of_state("CD"), JobPhase::kCompleted);
  for (const char* s :
       {"FAILED", "CANCELLED", "CANCELLED by 0", "CA", "TIMEOUT", "NODE_FAIL", "OUT_OF_MEMORY",
        "OOM", "PREEMPTED", "BOOT_FAIL", "DEADLINE", "REVOKED", "SPECIAL_EXIT"}) {
    EXPECT_EQ(phase_of_state(s), JobPhase::kEnded) << s;
  }
  EXPECT_EQ(phase_of_state(""), JobPhase::kGone);
}

JobStatus job(const char* state, const char* reason = "None", const char* exit = "") {
  JobStatus j;
  j.job_id = "17";
  j.state = state;
  j.reason = reason;
  j.exit_code = exit;
  j.phase = phase_of_state(state);
  return j;
}

TEST(SlurmStates, RunDecisions) {
  // Alive jobs never change the run, whatever its state.
  for (const char* s : {"PENDING", "RUNNING", "COMPLETING"}) {
    for (RunSide side :
         {RunSide::kQueued, RunSide::kRunning, RunSide::kRequeued, RunSide::kFinished}) {
      EXPECT_EQ(decide(job(s), side, false).action, RunAction::kNone) << s;
      EXPECT_EQ(decide(job(s), side, true).action, RunAction::kNone) << s;
    }
  }
  // A finished run is never touched.
  for (const char* s : {"COMPLETED", "FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL", ""}) {
    EXPECT_EQ(decide(job(s), RunSide::kFinished, false).action, RunAction::kNone) << s;
  }
  // Ended before the worker started the run: FAILED with the state, reason and exit code.
  const RunDecision never =
      decide(job("FAILED", "NonZeroExitCode", "127:0"), RunSide::kQueued, false);
  EXPECT_EQ(never.action, RunAction::kFail);
  EXPECT_NE(never.message.find("Slurm job 17 FAILED (reason NonZeroExitCode, exit code 127:0)"),
            std::string::npos);
  EXPECT_EQ(decide(job("CANCELLED", "Resources"), RunSide::kQueued, false).action,
            RunAction::kFail);
  EXPECT_EQ(decide(job("COMPLETED"), RunSide::kQueued, false).action, RunAction::kFail);
  // Cancelled by the server: CANCELLED.
  EXPECT_EQ(decide(job("CANCELLED"), RunSide::kQueued, true).action, RunAction::kCancelled);
  EXPECT_EQ(decide(job("CANCELLED"), RunSide::kRunning, true).action, RunAction::kCancelled);
  // Ended while the worker held the run.
  for (const char* s : {"TIMEOUT", "OUT_OF_MEMORY", "DEADLINE", "CANCELLED"}) {
    const RunDecision d = decide(job(s, "TimeLimit", "0:15"), RunSide::kRunning, false);
    EXPECT_EQ(d.action, RunAction::kFail) << s;
    EXPECT_NE(d.message.find(std::string("Slurm job 17 ") + s), std::string::npos) << d.message;
  }
  for (const char* s : {"FAILED", "NODE_FAIL", "BOOT_FAIL", "PREEMPTED"}) {
    EXPECT_EQ(decide(job(s), RunSide::kRunning, false).action, RunAction::kAwaitLease) << s;
  }
  const RunDecision completed = decide(job("COMPLETED", "None", "0:0"), RunSide::kRunning, false);
  EXPECT_EQ(completed.action, RunAction::kFail);
  EXPECT_NE(completed.message.find("had not finished"), std::string::npos);
  // Queued again after a lost lease, or lost by Slurm before starting: a new job.
  EXPECT_EQ(decide(job("FAILED"), RunSide::kRequeued, false).action, RunAction::kResubmit);
  EXPECT_EQ(decide(job("NODE_FAIL"), RunSide::kRequeued, false).action, RunAction::kResubmit);
  // A worker that gave its lease back when Slurm stopped it for a limit: not again.
  EXPECT_EQ(decide(job("TIMEOUT", "TimeLimit"), RunSide::kRequeued, false).action,
            RunAction::kFail);
  EXPECT_EQ(decide(job("CANCELLED"), RunSide::kRequeued, false).action, RunAction::kFail);
  EXPECT_EQ(decide(job(""), RunSide::kQueued, false).action, RunAction::kResubmit);
  EXPECT_EQ(decide(job(""), RunSide::kRunning, false).action, RunAction::kAwaitLease);
  EXPECT_EQ(decide(job(""), RunSide::kQueued, true).action, RunAction::kCancelled);
}

TEST(Command, RunsArgvWithoutShell) {
  const CommandResult r = run_command({"/bin/echo", "a b", "$HOME", "*"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out, "a b $HOME *\n");
  const CommandResult sh = run_command({"sh", "-c", "echo err >&2; exit 3"});
  EXPECT_EQ(sh.exit_code, 3);
  EXPECT_EQ(sh.err, "err\n");
  EXPECT_FALSE(sh.ok());
}

TEST(Command, FeedsStdin) {
  CommandOptions options;
  options.stdin_data = "line one\nline two\n";
  const CommandResult r = run_command({"cat"}, options);
  EXPECT_EQ(r.out, options.stdin_data);
  // A child that exits without reading its input does not take this process down (SIGPIPE).
  options.stdin_data.assign(1 << 20, 'x');
  const CommandResult early = run_command({"true"}, options);
  EXPECT_EQ(early.exit_code, 0);
}

TEST(Command, MissingProgramAndTimeout) {
  const CommandResult missing = run_command({"/nonexistent/sbatch"});
  EXPECT_EQ(missing.exit_code, 127);
  EXPECT_NE(missing.err.find("/nonexistent/sbatch"), std::string::npos);
  CommandOptions options;
  options.timeout = std::chrono::milliseconds(300);
  const auto start = std::chrono::steady_clock::now();
  const CommandResult slow = run_command({"sleep", "30"}, options);
  EXPECT_TRUE(slow.timed_out);
  EXPECT_EQ(slow.exit_code, 128 + 9);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10));
  EXPECT_THROW(run_command({}), std::invalid_argument);
}

TEST(Command, ClientErrorsCarryStderr) {
  SlurmCommands commands;
  commands.sbatch = "/nonexistent/sbatch";
  commands.scontrol = "false";
  const SlurmClient client(commands);
  JobRequest request;
  request.partition = "p";
  request.command = {"true"};
  try {
    client.submit(request);
    FAIL();
  } catch (const SlurmError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot start /nonexistent/sbatch"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(client.hold("12"), SlurmError);
  EXPECT_THROW(client.query({"12; rm -rf /"}), std::invalid_argument);
}

}  // namespace
}  // namespace basintwin::server::slurm
