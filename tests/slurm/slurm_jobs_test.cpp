// The Slurm client against the real single-node Slurm of scripts/slurm-local (the CTest
// fixture `slurm` brings it up before and down after): submission with the command as an
// argument vector, states and reasons as squeue and scontrol report them, cancellation of a
// pending and of a running job, partition checks, unknown jobs.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <functional>
#include <sstream>
#include <thread>

#include "server/slurm/slurm_client.hpp"
#include "tests/testing/temp_dir.hpp"

namespace basintwin {
namespace {

using namespace std::chrono_literals;
using server::slurm::JobPhase;
using server::slurm::JobRequest;
using server::slurm::JobStatus;
using server::slurm::SlurmClient;
using server::slurm::SlurmError;

std::string partition_name() {
  const char* p = std::getenv("BASINTWIN_SLURM_PARTITION");
  return p != nullptr && *p != '\0' ? p : "basintwin";
}

std::string slurp(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class SlurmJobs : public testing::TempDirTest {
 protected:
  JobRequest request(std::vector<std::string> command) {
    JobRequest r;
    r.partition = partition_name();
    r.job_name = "basintwin-test";
    r.output = temp_path() / "slurm-%j.out";
    r.work_dir = temp_path();
    r.command = std::move(command);
    return r;
  }
  // squeue until pred holds (30 s bound); returns the last status seen.
  JobStatus wait_for(const std::string& id, const std::function<bool(const JobStatus&)>& pred) {
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    JobStatus last;
    while (std::chrono::steady_clock::now() < deadline) {
      last = client_.query({id}).at(id);
      if (pred(last)) return last;
      std::this_thread::sleep_for(100ms);
    }
    ADD_FAILURE() << "job " << id << " still " << last.state << " (" << last.reason
                  << ") after 30 s";
    return last;
  }
  static bool ended(const JobStatus& j) {
    return j.phase == JobPhase::kCompleted || j.phase == JobPhase::kEnded;
  }
  SlurmClient client_;
};

TEST_F(SlurmJobs, CommandRunsAsArgumentsAndCompletes) {
  // Arguments a shell would expand or split arrive as they were given.
  const auto out = temp_path() / "args.txt";
  const std::string id = client_.submit(request(
      {"/bin/sh", "-c", "printf '%s|' \"$@\" > \"$0\"", out.string(), "a b", "$HOME", "*", "x;y"}));
  const JobStatus done = wait_for(id, ended);
  EXPECT_EQ(done.state, "COMPLETED");
  EXPECT_EQ(done.phase, JobPhase::kCompleted);
  EXPECT_EQ(slurp(out), "a b|$HOME|*|x;y|");
  const JobStatus shown = client_.show(id);
  EXPECT_EQ(shown.exit_code, "0:0");
  EXPECT_TRUE(std::filesystem::exists(temp_path() / ("slurm-" + id + ".out")));
}

TEST_F(SlurmJobs, FailingJobShowsStateReasonAndExitCode) {
  const std::string id =
      client_.submit(request({"/bin/sh", "-c", "echo 'diverged at t=3' >&2; exit 3"}));
  const JobStatus done = wait_for(id, ended);
  EXPECT_EQ(done.state, "FAILED");
  EXPECT_EQ(done.reason, "NonZeroExitCode");
  const JobStatus shown = client_.show(id);
  EXPECT_EQ(shown.exit_code, "3:0");
  EXPECT_EQ(server::slurm::describe(shown),
            "Slurm job " + id + " FAILED (reason NonZeroExitCode, exit code 3:0)");
  // The job's stderr went to its output file, where a researcher reads it.
  EXPECT_NE(slurp(temp_path() / ("slurm-" + id + ".out")).find("diverged at t=3"),
            std::string::npos);
}

TEST_F(SlurmJobs, CancelPendingAndRunning) {
  JobRequest held = request({"/bin/true"});
  held.hold = true;
  const std::string pending = client_.submit(held);
  const JobStatus p = client_.query({pending}).at(pending);
  EXPECT_EQ(p.state, "PENDING");
  EXPECT_EQ(p.reason, "JobHeldUser");
  EXPECT_EQ(p.phase, JobPhase::kWaiting);

  const std::string running = client_.submit(request({"/bin/sleep", "60"}));
  wait_for(running, [](const JobStatus& j) { return j.state == "RUNNING"; });
  client_.cancel(pending);
  client_.cancel(running);
  EXPECT_EQ(wait_for(pending, ended).state, "CANCELLED");
  EXPECT_EQ(wait_for(running, ended).state, "CANCELLED");
  // Cancelling a job that already ended is not an error.
  EXPECT_NO_THROW(client_.cancel(running));
}

TEST_F(SlurmJobs, HoldAndRelease) {
  JobRequest held = request({"/bin/true"});
  held.hold = true;
  const std::string id = client_.submit(held);
  EXPECT_EQ(client_.query({id}).at(id).reason, "JobHeldUser");
  client_.release(id);
  EXPECT_EQ(wait_for(id, ended).state, "COMPLETED");
}

TEST_F(SlurmJobs, KilledJobIsFailedWithTheSignal) {
  const std::string id = client_.submit(request({"/bin/sh", "-c", "kill -9 $$"}));
  const JobStatus done = wait_for(id, ended);
  EXPECT_EQ(done.state, "FAILED");
  EXPECT_EQ(client_.show(id).exit_code, "0:9");
}

TEST_F(SlurmJobs, UnknownJobsAreGone) {
  const std::string id = client_.submit(request({"/bin/true"}));
  const auto both = client_.query({id, "987654"});
  EXPECT_NE(both.at(id).phase, JobPhase::kGone);
  EXPECT_EQ(both.at("987654").phase, JobPhase::kGone);
  EXPECT_EQ(client_.query({"987654"}).at("987654").phase, JobPhase::kGone);
  EXPECT_EQ(client_.show("987654").phase, JobPhase::kGone);
  wait_for(id, ended);
}

TEST_F(SlurmJobs, PartitionChecks) {
  const auto p = client_.partition(partition_name());
  EXPECT_EQ(p.name, partition_name());
  EXPECT_EQ(p.state, "UP");
  EXPECT_EQ(client_.max_cpus_per_node(partition_name()),
            static_cast<int>(::sysconf(_SC_NPROCESSORS_ONLN)));
  try {
    client_.partition("no-such-partition");
    FAIL();
  } catch (const SlurmError& e) {
    EXPECT_NE(std::string(e.what()).find("no partition 'no-such-partition'"), std::string::npos)
        << e.what();
  }
  JobRequest bad = request({"/bin/true"});
  bad.partition = "no-such-partition";
  try {
    client_.submit(bad);
    FAIL();
  } catch (const SlurmError& e) {
    // sbatch's own stderr is in the message.
    EXPECT_NE(std::string(e.what()).find("invalid partition"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace basintwin
