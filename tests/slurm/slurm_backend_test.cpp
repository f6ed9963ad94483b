// SlurmExecutor in this process, on a real Store and the real single-node Slurm (fixture
// `slurm`), with a stand-in worker: a shell script in the job's place that records its
// arguments and then does what the test asks (exit with a code, or sleep), so that the
// executor's side of every transition is checked without the engine: the job command, the
// stored job id, a job that ends before its worker started the run, cancel of a pending and
// a running job, enqueue twice, a restart that re-attaches instead of resubmitting. The real
// worker is exercised end to end in slurm_executor_test.cpp.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <functional>
#include <sstream>
#include <thread>

#include "server/slurm/slurm_executor.hpp"
#include "server/storage/store.hpp"
#include "tests/testing/process.hpp"
#include "tests/testing/temp_dir.hpp"

namespace basintwin {
namespace {

using namespace std::chrono_literals;
using server::RunState;
using server::Store;
namespace slurm = server::slurm;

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

// The jobs named `name` that run in `work_dir` (every test has its own data directory, while
// job names repeat: run ids start at 1 in each new database and squeue keeps ended jobs).
std::vector<slurm::JobStatus> jobs_named(const std::string& name,
                                         const std::filesystem::path& work_dir) {
  const auto r = testing::run_process(
      "/usr/bin/squeue", {"--noheader", "--states=all", "--format=%i|%T|%r|%Z", "--name=" + name});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  std::string mine;
  std::stringstream lines(r.out);
  for (std::string line; std::getline(lines, line);) {
    if (line.size() > work_dir.string().size() &&
        line.substr(line.size() - work_dir.string().size()) == work_dir.string()) {
      mine += line + "\n";
    }
  }
  auto jobs = slurm::parse_squeue(mine);
  std::sort(jobs.begin(), jobs.end(), [](const auto& a, const auto& b) {
    return std::stoll(a.job_id) < std::stoll(b.job_id);
  });
  return jobs;
}

class SlurmBackend : public testing::TempDirTest {
 protected:
  void SetUp() override {
    testing::TempDirTest::SetUp();
    data_ = temp_path() / "data";
    std::filesystem::create_directories(data_);
    store_ = std::make_unique<Store>(data_);
    // The stand-in worker: `worker --server A --run ID [...]`; records its arguments in
    // args-ID, then follows DATA/mode-ID ("exit N" or "sleep S"; default exit 0).
    worker_ = temp_path() / "fake-worker";
    std::ofstream(worker_) << "#!/bin/sh\n"
                              "id=$5\n"
                              "printf '%s\\n' \"$@\" > \"args-$id\"\n"
                              "mode=$(cat \"mode-$id\" 2>/dev/null || echo 'exit 0')\n"
                              "echo \"fake worker for run $id: $mode\"\n"
                              "case \"$mode\" in\n"
                              "  exit*) exit ${mode#exit } ;;\n"
                              "  sleep*) exec sleep ${mode#sleep } ;;\n"
                              "esac\n";
    std::filesystem::permissions(worker_, std::filesystem::perms::owner_all);
  }
  void TearDown() override {
    if (executor_) executor_->shutdown(0ms);
    for (const auto& [id, name] : names_) {
      for (const auto& j : jobs_named(name, data_))
        testing::run_process("/usr/bin/scancel", {j.job_id});
    }
  }

  slurm::SlurmExecutorOptions options() {
    slurm::SlurmExecutorOptions o;
    o.partition = partition_name();
    o.worker_server = "127.0.0.1:1";
    o.worker_binary = worker_;
    o.worker_token_file = temp_path() / "token";
    o.data_dir = data_;
    o.poll_interval = 200ms;
    o.cpus = cpus_;
    return o;
  }

  void start() {
    executor_ = std::make_unique<slurm::SlurmExecutor>(*store_, options(),
                                                       [this](const server::RunRecord& run) {
                                                         std::lock_guard lock(mutex_);
                                                         ++notified_[run.id];
                                                       });
    executor_->recover();
  }

  std::int64_t queue_run(const std::string& mode) {
    server::NewBatch batch;
    batch.kind = server::BatchKind::kSingle;
    batch.phases_deg = {0.0};
    server::NewRun run;
    run.case_name = "F11";
    run.spec_json = "{\"n\":" + std::to_string(names_.size()) + "}";
    run.spec_hash = "h" + std::to_string(names_.size());
    run.engine_version = "e";
    const auto created = store_->create_batch(batch, {run});
    const std::int64_t id = created->run_ids.at(0);
    std::ofstream(data_ / ("mode-" + std::to_string(id))) << mode;
    names_[id] = "basintwin-run-" + std::to_string(id);
    return id;
  }

  server::RunRecord wait_run(std::int64_t id,
                             const std::function<bool(const server::RunRecord&)>& pred) {
    const auto deadline = std::chrono::steady_clock::now() + 60s;
    server::RunRecord run;
    while (std::chrono::steady_clock::now() < deadline) {
      run = *store_->get_run(id);
      if (pred(run)) return run;
      std::this_thread::sleep_for(100ms);
    }
    ADD_FAILURE() << "run " << id << " is " << server::to_string(run.state) << " job '"
                  << run.executor_job << "' error '" << run.error << "'";
    return run;
  }
  std::vector<slurm::JobStatus> wait_jobs(
      std::int64_t id, const std::function<bool(const std::vector<slurm::JobStatus>&)>& pred) {
    const auto deadline = std::chrono::steady_clock::now() + 60s;
    std::vector<slurm::JobStatus> jobs;
    while (std::chrono::steady_clock::now() < deadline) {
      jobs = jobs_named(names_.at(id), data_);
      if (pred(jobs)) return jobs;
      std::this_thread::sleep_for(100ms);
    }
    ADD_FAILURE() << "jobs of run " << id << ": " << jobs.size();
    return jobs;
  }
  // Until the executor's Slurm thread has made `n` more passes than it had made now (each
  // pass ends with pending submissions done); false after 30 s.
  bool wait_passes(std::uint64_t n) {
    const std::uint64_t target = executor_->loop_passes() + n;
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    while (executor_->loop_passes() < target) {
      if (std::chrono::steady_clock::now() > deadline) return false;
      std::this_thread::sleep_for(10ms);
    }
    return true;
  }
  static bool has_job(const server::RunRecord& r) { return !r.executor_job.empty(); }
  static bool one_running(const std::vector<slurm::JobStatus>& j) {
    return j.size() == 1 && j[0].state == "RUNNING";
  }
  static bool one_ended(const std::vector<slurm::JobStatus>& j) {
    return j.size() == 1 &&
           (j[0].phase == slurm::JobPhase::kEnded || j[0].phase == slurm::JobPhase::kCompleted);
  }

  std::filesystem::path data_;
  std::filesystem::path worker_;
  std::unique_ptr<Store> store_;
  std::unique_ptr<slurm::SlurmExecutor> executor_;
  std::map<std::int64_t, std::string> names_;
  std::mutex mutex_;
  std::map<std::int64_t, int> notified_;
  int cpus_ = 1;
};

TEST_F(SlurmBackend, QueuedRunBecomesOneJobWithTheWorkerCommand) {
  const auto id = queue_run("sleep 30");
  start();
  const auto run = wait_run(id, has_job);
  const auto jobs = wait_jobs(id, one_running);
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(run.executor_job, jobs[0].job_id);
  // The command the job runs: the worker binary with the server, run and token file.
  std::string args;
  for (int i = 0; i < 50 && args.empty(); ++i) {
    args = slurp(data_ / ("args-" + std::to_string(id)));
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_EQ(args, "worker\n--server\n127.0.0.1:1\n--run\n" + std::to_string(id) +
                      "\n--token-file\n" + (temp_path() / "token").string() + "\n");
  // A second enqueue of a run whose job has not started it submits nothing: checked once the
  // Slurm thread has been through a whole pass that began after the enqueue.
  executor_->enqueue(id);
  ASSERT_TRUE(wait_passes(2));
  EXPECT_EQ(jobs_named(names_.at(id), data_).size(), 1u);
  EXPECT_EQ(executor_->running_count(), 1);
}

TEST_F(SlurmBackend, JobEndingBeforeTheWorkerStartedFailsTheRunWithTheSlurmState) {
  const auto id = queue_run("exit 3");
  start();
  const auto run = wait_run(id, [](const auto& r) { return r.state == RunState::kFailed; });
  EXPECT_NE(
      run.error.find(
          "Slurm job " + run.executor_job +
          " FAILED (reason NonZeroExitCode, exit code 3:0) before its worker started the run"),
      std::string::npos)
      << run.error;
  const auto out = data_ / "logs" / ("slurm-" + run.executor_job + ".out");
  EXPECT_NE(run.error.find(out.string()), std::string::npos) << run.error;
  EXPECT_NE(slurp(out).find("fake worker for run " + std::to_string(id)), std::string::npos);
  // The store shows FAILED as soon as the Slurm thread writes it; the thread publishes after
  // the write, within the same pass: wait for that pass to end (under load the check ran
  // between the two and saw one notification).
  ASSERT_TRUE(wait_passes(1));
  std::lock_guard lock(mutex_);
  EXPECT_GE(notified_[id], 2) << "submitted and failed were published";
}

TEST_F(SlurmBackend, CancelReachesPendingAndRunningJobs) {
  // Every job takes the whole node, so the second one waits for the first.
  cpus_ = static_cast<int>(::sysconf(_SC_NPROCESSORS_ONLN));
  const auto running = queue_run("sleep 60");
  start();
  wait_jobs(running, one_running);
  const auto pending = queue_run("exit 0");
  executor_->enqueue(pending);
  wait_run(pending, has_job);
  const auto waiting = wait_jobs(pending, [](const auto& j) {
    return j.size() == 1 && j[0].state == "PENDING" && j[0].reason == "Resources";
  });
  ASSERT_EQ(waiting.size(), 1u);
  for (const auto id : {pending, running}) {
    ASSERT_TRUE(store_->cancel_run(id));  // the core stores CANCELLED, then tells the backend
    EXPECT_TRUE(executor_->request_cancel(id));
  }
  for (const auto id : {pending, running}) {
    const auto jobs = wait_jobs(id, one_ended);
    EXPECT_EQ(jobs.at(0).state, "CANCELLED");
    EXPECT_EQ(store_->get_run(id)->state, RunState::kCancelled);
  }
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (executor_->running_count() > 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_EQ(executor_->running_count(), 0) << "ended jobs of finished runs are no longer followed";
  EXPECT_FALSE(executor_->request_cancel(running));
}

TEST_F(SlurmBackend, RestartReattachesInsteadOfResubmitting) {
  const auto id = queue_run("sleep 60");
  start();
  const std::string job = wait_run(id, has_job).executor_job;
  wait_jobs(id, one_running);
  executor_->shutdown(0ms);
  executor_.reset();
  EXPECT_EQ(jobs_named(names_.at(id), data_).at(0).state, "RUNNING")
      << "shutdown leaves jobs in Slurm";
  // A new process: the run is still QUEUED (the stand-in never leases it) with its live job.
  start();
  EXPECT_EQ(executor_->running_count(), 1);
  // Two passes of the new Slurm thread: it has submitted what recover() left pending and
  // polled squeue at least once (the first pass polls at once).
  ASSERT_TRUE(wait_passes(2));
  const auto jobs = jobs_named(names_.at(id), data_);
  ASSERT_EQ(jobs.size(), 1u) << "no second sbatch";
  EXPECT_EQ(jobs[0].job_id, job);
  // The re-attached job is followed: an administrator's scancel fails the run.
  testing::run_process("/usr/bin/scancel", {job});
  const auto run = wait_run(id, [](const auto& r) { return r.state == RunState::kFailed; });
  EXPECT_NE(run.error.find("Slurm job " + job + " CANCELLED"), std::string::npos) << run.error;
  EXPECT_EQ(run.executor_job, job);
}

TEST_F(SlurmBackend, OptionsAreValidated) {
  auto expect_refused = [&](const slurm::SlurmExecutorOptions& o, const std::string& what) {
    try {
      slurm::SlurmExecutor executor(*store_, o, {});
      ADD_FAILURE() << "accepted: " << what;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  auto o = options();
  o.partition = "no-such-partition";
  expect_refused(o, "slurm-partition = 'no-such-partition'");
  o = options();
  o.cpus = 0;
  expect_refused(o, "slurm-cpus = 0: must be >= 1");
  o = options();
  o.cpus = static_cast<int>(::sysconf(_SC_NPROCESSORS_ONLN)) + 1;
  expect_refused(o, "offers at most " + std::to_string(o.cpus - 1) + " CPUs on one node");
  o = options();
  o.time_limit = "2 hours";
  expect_refused(o, "slurm-time: time limit '2 hours' is not a Slurm time");
  o = options();
  o.account = "a,b";
  expect_refused(o, "slurm-account = 'a,b'");
  o = options();
  o.time_limit = "1-0";
  EXPECT_NO_THROW(slurm::SlurmExecutor(*store_, o, {}));
}

}  // namespace
}  // namespace basintwin
