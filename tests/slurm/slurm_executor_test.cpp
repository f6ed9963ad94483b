// The Slurm run backend end to end: a real `basintwin-server serve --executor slurm` on
// loopback, the real single-node Slurm of scripts/slurm-local (fixture `slurm`), every run a
// real Slurm job running `basintwin-server worker --run ID` with the real engine, driven with
// the real CLI `basintwin`. Each test is bounded (waits of at most 90 s, usually seconds).
//
// A pending job is made by filling the node: --slurm-cpus equal to the node's CPUs makes
// every job take the whole node, so of two runs the second one's job waits (Resources).
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "server/slurm/slurm_client.hpp"
#include "server/storage/store.hpp"
#include "tests/testing/process.hpp"
#include "tests/testing/server_process.hpp"
#include "tests/testing/temp_dir.hpp"

namespace basintwin {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;
namespace slurm = server::slurm;

std::string partition_name() {
  const char* p = std::getenv("BASINTWIN_SLURM_PARTITION");
  return p != nullptr && *p != '\0' ? p : "basintwin";
}

int node_cpus() { return static_cast<int>(::sysconf(_SC_NPROCESSORS_ONLN)); }

std::string slurp(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The Slurm jobs of a run (the executor names them basintwin-run-ID and starts them in the
// data directory), oldest first. Names repeat across tests (each database starts at run 1,
// and squeue keeps ended jobs), directories do not.
std::vector<slurm::JobStatus> jobs_of_run(std::int64_t run_id,
                                          const std::filesystem::path& work_dir) {
  const auto r =
      testing::run_process("/usr/bin/squeue", {"--noheader", "--states=all", "--format=%i|%T|%r|%Z",
                                               "--name=basintwin-run-" + std::to_string(run_id)});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const std::string dir = work_dir.string();
  std::string mine;
  std::stringstream lines(r.out);
  for (std::string line; std::getline(lines, line);) {
    if (line.size() > dir.size() && line.compare(line.size() - dir.size(), dir.size(), dir) == 0 &&
        line[line.size() - dir.size() - 1] == '|') {
      mine += line + "\n";
    }
  }
  auto jobs = slurm::parse_squeue(mine);
  std::sort(jobs.begin(), jobs.end(), [](const auto& a, const auto& b) {
    return std::stoll(a.job_id) < std::stoll(b.job_id);
  });
  return jobs;
}

// A catalogue case, with changes.
json catalogue_spec(const std::string& name, const std::function<void(json&)>& change = {}) {
  const auto r = testing::run_process(testing::project_binary("basintwin-server"),
                                      {"cases", "--output", "json"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  for (const auto& c : json::parse(r.out)) {
    if (c.at("name") == name) {
      json spec = c.at("spec");
      if (change) change(spec);
      return spec;
    }
  }
  ADD_FAILURE() << "no " << name << " in the catalogue";
  return {};
}

// The F11 catalogue case, with changes.
json f11_spec(const std::function<void(json&)>& change = {}) {
  return catalogue_spec("F11", change);
}

// F14 in the OpenFOAM tank (docs/cfd.md), wave-only, on a coarse mesh, focused at the end of a
// short run. The flap is the emulated one: this is about the job, not the flap, and the moving
// mesh costs 4.5 times as much per step.
json tank_spec(double duration, int ranks) {
  return catalogue_spec("F14", [&](json& s) {
    s.erase("floater");
    s.erase("initial_offset");
    s["name"] = "F14tank";
    s["duration"] = duration;
    s["wave"]["focus_time"] = duration;
    s["solver"] = {{"kind", "openfoam"}, {"mesh", "M20H2"}, {"ranks", ranks}, {"flap", "emulated"}};
    s["gauges"] = {"WG9"};
  });
}

// The spread F14s in the 3D tank (docs/cfd.md, "The 3D tank"), wave-only, on the coarse 3D mesh
// (M10H2 with the default aspect 4: 24 x 10 x 18 = 4,320 cells, dy 3 m), the moving snake
// flap, focused at the end of a short run; gauges WG9 and WG4, which share x = 6.98 m and lie
// 3.8 and 2.2 m to either side of the focus's y (a 2D flume would give them one record).
json tank3d_spec(double duration, int ranks) {
  return catalogue_spec("F14s", [&](json& s) {
    s.erase("floater");
    s.erase("initial_offset");
    s["name"] = "F14s3dtank";
    s["duration"] = duration;
    s["wave"]["focus_time"] = duration;
    s["solver"] = {{"kind", "openfoam"}, {"mesh", "M10H2"}, {"dimensions", 3}, {"ranks", ranks}};
    s["gauges"] = {"WG9", "WG4"};
  });
}

// The columns of a CSV with a header line.
std::map<std::string, std::vector<double>> read_csv(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  std::vector<std::string> names;
  std::map<std::string, std::vector<double>> columns;
  if (!std::getline(in, line)) return columns;
  std::stringstream header(line);
  for (std::string name; std::getline(header, name, ',');) names.push_back(name);
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string cell;
    for (std::size_t i = 0; i < names.size() && std::getline(row, cell, ','); ++i) {
      columns[names[i]].push_back(std::stod(cell));
    }
  }
  return columns;
}

// A slow F11, for the tests that must act on a run while its worker still runs it (cancel,
// kill, restart the server): 480 s simulated on 480 frequencies (the group repeats after
// 485 s), about 8 s of one core here on a quiet machine. (The 120 s spread F11 this was
// before takes 1.3 s since the engine's speed-ups, and runs finished before the test acted.)
json slow_f11() {
  return f11_spec([](json& s) {
    s["duration"] = 480.0;
    s["wave"]["n_frequencies"] = 480;
  });
}

class SlurmExecutorTest : public testing::TempDirTest {
 protected:
  void TearDown() override {
    if (HasFailure()) {
      for (const auto& [name, server] : logs_)
        std::cerr << "---- " << name << ":\n" << slurp(server);
      std::error_code ec;
      for (const auto& entry : std::filesystem::directory_iterator(data_dir() / "logs", ec)) {
        std::cerr << "---- " << entry.path() << ":\n" << slurp(entry.path());
      }
    }
    if (server_) server_->stop();
    // Leave no job of this test behind for the next one.
    for (const std::int64_t id : runs_seen_) {
      for (const auto& j : jobs_of_run(id, data_dir())) {
        if (j.phase == slurm::JobPhase::kWaiting || j.phase == slurm::JobPhase::kActive) {
          testing::run_process("/usr/bin/scancel", {j.job_id});
        }
      }
    }
  }

  std::filesystem::path data_dir() const { return temp_path() / "data"; }

  std::vector<std::string> slurm_args(std::vector<std::string> extra) {
    std::vector<std::string> args{"serve",         "--data-dir",       data_dir().string(),
                                  "--grpc-listen", "127.0.0.1:{port}", "--executor",
                                  "slurm"};
    if (std::find(extra.begin(), extra.end(), "--slurm-partition") == extra.end()) {
      args.insert(args.end(), {"--slurm-partition", partition_name()});
    }
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }

  void start(std::vector<std::string> extra = {}, int port = 0) {
    const std::string name = "server-" + std::to_string(logs_.size()) + ".log";
    logs_.emplace_back(name, temp_path() / name);
    server_ = std::make_unique<testing::ServerProcess>(testing::project_binary("basintwin-server"),
                                                       slurm_args(std::move(extra)),
                                                       logs_.back().second, 60s, port);
  }

  // The CLI's JSON output (null for commands writing a file); a failing command fails the
  // test unless `may_fail` (then null).
  json cli(const std::vector<std::string>& args, bool may_fail = false) {
    std::vector<std::string> all{"--server", server_->address(), "--output", "json"};
    all.insert(all.end(), cli_globals_.begin(), cli_globals_.end());
    all.insert(all.end(), args.begin(), args.end());
    const auto r = testing::run_process(testing::project_binary("basintwin"), all);
    if (r.exit_code != 0) {
      if (!may_fail)
        ADD_FAILURE() << "basintwin " << args.front() << ": exit " << r.exit_code << ": " << r.err;
      return nullptr;
    }
    if (std::find(args.begin(), args.end(), "--out") != args.end()) return nullptr;
    try {
      return json::parse(r.out);
    } catch (const std::exception&) {
      ADD_FAILURE() << "not JSON: " << r.out << r.err;
      return nullptr;
    }
  }

  // Waits (bounded) until the batch's decomposition is stored, then writes it as CSV.
  void decomposition_csv(const std::string& batch, const std::filesystem::path& out) {
    for (int i = 0; i < 150; ++i) {
      if (!cli({"decomposition", batch, "--summary"}, true).is_null()) break;
      std::this_thread::sleep_for(200ms);
    }
    cli({"decomposition", batch, "--out", out.string()});
  }

  // Submits a spec (--fresh: always run); returns the run ids.
  std::vector<std::int64_t> submit(const json& spec, bool paired = false) {
    const auto file = temp_path() / ("spec-" + std::to_string(spec_count_++) + ".json");
    std::ofstream(file) << spec.dump();
    std::vector<std::string> args{"submit", "--spec", file.string(), "--fresh"};
    if (paired) args.push_back("--paired");
    const json out = cli(args);
    std::vector<std::int64_t> ids;
    for (const auto& r : out.at("runs")) ids.push_back(r.at("id").get<std::int64_t>());
    runs_seen_.insert(ids.begin(), ids.end());
    return ids;
  }

  json show(std::int64_t run_id) { return cli({"show", std::to_string(run_id)}); }

  // Polls until pred holds (bounded); returns the last run record.
  json wait_run(std::int64_t run_id, const std::function<bool(const json&)>& pred,
                std::chrono::seconds bound = 90s) {
    const auto deadline = std::chrono::steady_clock::now() + bound;
    json run;
    while (std::chrono::steady_clock::now() < deadline) {
      run = show(run_id);
      if (pred(run)) return run;
      std::this_thread::sleep_for(200ms);
    }
    ADD_FAILURE() << "run " << run_id << " still " << run.value("state", "?") << " after "
                  << bound.count() << " s: " << run.dump();
    return run;
  }
  static bool finished(const json& r) {
    const std::string s = r.value("state", "");
    return s == "succeeded" || s == "failed" || s == "cancelled";
  }
  static bool running(const json& r) { return r.value("state", "") == "running"; }

  std::vector<slurm::JobStatus> wait_jobs(
      std::int64_t run_id, const std::function<bool(const std::vector<slurm::JobStatus>&)>& pred) {
    const auto deadline = std::chrono::steady_clock::now() + 60s;
    std::vector<slurm::JobStatus> jobs;
    while (std::chrono::steady_clock::now() < deadline) {
      jobs = jobs_of_run(run_id, data_dir());
      if (pred(jobs)) return jobs;
      std::this_thread::sleep_for(200ms);
    }
    std::string seen;
    for (const auto& j : jobs) {
      seen += ' ';
      seen += slurm::describe(j);
    }
    ADD_FAILURE() << "jobs of run " << run_id << ":" << seen;
    return jobs;
  }
  static bool job_alive(const slurm::JobStatus& j) {
    return j.phase == slurm::JobPhase::kWaiting || j.phase == slurm::JobPhase::kActive;
  }

  // A tank run of `ranks` MPI ranks: it SUCCEEDED as one COMPLETED Slurm job of that many
  // tasks whose worker ran the solver under mpirun on the job's own allocation (no
  // --oversubscribe, which it needs only outside a job). Failures are reported; returns the
  // job's output (empty when there was no single job).
  std::string expect_tank_job(std::int64_t run_id, int ranks, std::chrono::seconds bound) {
    const json run = wait_run(run_id, finished, bound);
    EXPECT_EQ(run.value("state", ""), "succeeded") << run.dump();
    const auto jobs =
        wait_jobs(run_id, [](const auto& j) { return j.size() == 1 && !job_alive(j[0]); });
    if (jobs.size() != 1) {
      ADD_FAILURE() << "run " << run_id << " has " << jobs.size() << " jobs; one job per run";
      return "";
    }
    EXPECT_EQ(jobs[0].state, "COMPLETED");
    const auto job =
        testing::run_process("/usr/bin/scontrol", {"show", "job", "-o", jobs[0].job_id});
    EXPECT_NE(job.out.find(" NumTasks=" + std::to_string(ranks) + " "), std::string::npos)
        << job.out;
    const std::string out = slurp(data_dir() / "logs" / ("slurm-" + jobs[0].job_id + ".out"));
    const auto solver = out.find("mpirun -np " + std::to_string(ranks));
    if (solver == std::string::npos) {
      ADD_FAILURE() << "the job did not run the solver under mpirun -np " << ranks << ": " << out;
      return out;
    }
    const std::string line = out.substr(solver, out.find('\n', solver) - solver);
    EXPECT_EQ(line.find("--oversubscribe"), std::string::npos)
        << "the solver takes the job's allocation: " << line;
    return out;
  }

  // The executor_job the store holds for each run (read from the database file).
  std::map<std::int64_t, std::string> stored_jobs(const std::vector<std::int64_t>& ids) {
    server::Store store(data_dir());
    std::map<std::int64_t, std::string> out;
    for (const std::int64_t id : ids) out[id] = store.get_run(id)->executor_job;
    return out;
  }

  std::unique_ptr<testing::ServerProcess> server_;
  std::vector<std::pair<std::string, std::filesystem::path>> logs_;
  std::set<std::int64_t> runs_seen_;
  int spec_count_ = 0;
  std::vector<std::string> cli_globals_;  // --token-file, --tls-ca for every CLI call
};

TEST_F(SlurmExecutorTest, F11PairMatchesALocalRun) {
  start();
  const auto ids = submit(f11_spec(), /*paired=*/true);
  ASSERT_EQ(ids.size(), 2u);
  for (const auto id : ids) {
    const json run = wait_run(id, finished);
    ASSERT_EQ(run.value("state", ""), "succeeded") << run.dump();
    const auto jobs =
        wait_jobs(id, [](const auto& j) { return j.size() == 1 && !job_alive(j[0]); });
    ASSERT_EQ(jobs.size(), 1u) << "one job per run";
    EXPECT_EQ(jobs[0].state, "COMPLETED");
    const std::string out = slurp(data_dir() / "logs" / ("slurm-" + jobs[0].job_id + ".out"));
    EXPECT_FALSE(out.empty()) << "the worker's log is in the job's output file";
  }
  const json batch_runs = show(ids[0]);
  const std::string batch = std::to_string(batch_runs.at("batch_id").get<std::int64_t>());
  const auto slurm_csv = temp_path() / "slurm_parts.csv";
  decomposition_csv(batch, slurm_csv);
  const auto slurm_series = temp_path() / "slurm_crest.csv";
  cli({"series", std::to_string(ids[0]), "--out", slurm_series.string()});
  server_->stop();
  const auto slurm_stored = stored_jobs(ids);
  for (const auto id : ids)
    EXPECT_EQ(slurm_stored.at(id), jobs_of_run(id, data_dir()).at(0).job_id);

  // The same pair on the local executor, in another data directory.
  logs_.emplace_back("local.log", temp_path() / "local.log");
  server_ = std::make_unique<testing::ServerProcess>(
      testing::project_binary("basintwin-server"),
      std::vector<std::string>{"serve", "--data-dir", (temp_path() / "local").string(),
                               "--grpc-listen", "127.0.0.1:{port}"},
      logs_.back().second);
  const auto local_ids = submit(f11_spec(), true);
  for (const auto id : local_ids) ASSERT_EQ(wait_run(id, finished).value("state", ""), "succeeded");
  const std::string local_batch =
      std::to_string(show(local_ids[0]).at("batch_id").get<std::int64_t>());
  const auto local_csv = temp_path() / "local_parts.csv";
  decomposition_csv(local_batch, local_csv);
  const auto local_series = temp_path() / "local_crest.csv";
  cli({"series", std::to_string(local_ids[0]), "--out", local_series.string()});
  // The same engine on the same spec, float64 samples uploaded as they are: the same
  // numbers, hence the same CSV text (17 significant digits).
  const std::string parts = slurp(slurm_csv);
  EXPECT_GT(parts.size(), 100000u);
  EXPECT_TRUE(parts == slurp(local_csv)) << "decompositions differ";
  EXPECT_TRUE(slurp(slurm_series) == slurp(local_series)) << "crest series differ";
}

TEST_F(SlurmExecutorTest, CancelPendingAndRunningJobs) {
  // Each job takes the whole node, so the second one waits for the first.
  start({"--slurm-cpus", std::to_string(node_cpus())});
  const auto first = submit(slow_f11()).at(0);
  const auto second = submit(slow_f11()).at(0);
  wait_run(first, running);
  const auto pending = wait_jobs(second, [](const auto& j) {
    return j.size() == 1 && j[0].state == "PENDING" && j[0].reason == "Resources";
  });
  ASSERT_EQ(pending.size(), 1u);

  cli({"cancel", std::to_string(second)});
  EXPECT_EQ(wait_run(second, finished).value("state", ""), "cancelled");
  const auto cancelled =
      wait_jobs(second, [](const auto& j) { return j.size() == 1 && !job_alive(j[0]); });
  EXPECT_EQ(cancelled.at(0).state, "CANCELLED");

  cli({"cancel", std::to_string(first)});
  EXPECT_EQ(wait_run(first, finished).value("state", ""), "cancelled");
  const auto stopped =
      wait_jobs(first, [](const auto& j) { return j.size() == 1 && !job_alive(j[0]); });
  EXPECT_NE(stopped.at(0).state, "RUNNING");
  // Nothing was submitted again for either.
  EXPECT_EQ(jobs_of_run(first, data_dir()).size(), 1u);
  EXPECT_EQ(jobs_of_run(second, data_dir()).size(), 1u);
}

TEST_F(SlurmExecutorTest, FailuresShowTheirReason) {
  start({"--slurm-cpus", std::to_string(node_cpus())});
  // Passes validation, then the engine refuses the paper floater with a 100 m front line
  // for its static solve (a run-time failure on the compute node): the worker reports the
  // engine's message. (This used to be a 1 m heave, 30 deg pitch decay on which the mooring
  // solver gave up at t = 0.825 s; since issue 18 the lines carry it.)
  const auto diverging = submit(f11_spec([](json& s) {
                           const char* src = std::getenv("BASINTWIN_SOURCE_DIR");
                           std::ifstream in(std::string(src != nullptr ? src : ".") +
                                            "/engine/floaters/data/tetrasub-1to40.json");
                           json floater = json::parse(in);
                           floater["mooring"]["lines"][0]["length"] = 100.0;
                           s["floater"] = floater;
                         })).at(0);
  const json failed = wait_run(diverging, finished);
  EXPECT_EQ(failed.value("state", ""), "failed");
  EXPECT_NE(failed.value("error", "").find("mooring.lines[0].length = 100 m is far too long"),
            std::string::npos)
      << failed.dump();

  // Jobs an administrator cancels: the run fails with the Slurm state, before and while its
  // worker runs it.
  const auto busy = submit(slow_f11()).at(0);
  const auto waiting = submit(slow_f11()).at(0);
  wait_run(busy, running);
  const auto pending =
      wait_jobs(waiting, [](const auto& j) { return j.size() == 1 && j[0].state == "PENDING"; });
  ASSERT_EQ(pending.size(), 1u);
  testing::run_process("/usr/bin/scancel", {pending[0].job_id});
  const json before = wait_run(waiting, finished);
  EXPECT_EQ(before.value("state", ""), "failed");
  EXPECT_NE(before.value("error", "").find("Slurm job " + pending[0].job_id + " CANCELLED"),
            std::string::npos)
      << before.dump();
  EXPECT_NE(before.value("error", "").find("before its worker started the run"), std::string::npos);
  EXPECT_NE(before.value("error", "").find("logs/slurm-" + pending[0].job_id + ".out"),
            std::string::npos);

  const auto busy_job = jobs_of_run(busy, data_dir()).at(0).job_id;
  testing::run_process("/usr/bin/scancel", {busy_job});
  const json during = wait_run(busy, finished);
  EXPECT_EQ(during.value("state", ""), "failed");
  EXPECT_NE(during.value("error", "").find("Slurm job " + busy_job + " CANCELLED"),
            std::string::npos)
      << during.dump();
  EXPECT_NE(during.value("error", "").find("while its worker ran the run"), std::string::npos);
}

TEST_F(SlurmExecutorTest, ServerKilledJobsAreReattachedNotResubmitted) {
  start({"--lease-ttl", "20"});
  const auto a = submit(slow_f11()).at(0);
  const auto b = submit(slow_f11()).at(0);
  wait_run(a, running);
  wait_run(b, running);
  const auto before = stored_jobs({a, b});
  ASSERT_FALSE(before.at(a).empty());
  ASSERT_FALSE(before.at(b).empty());
  const int port = server_->port();
  EXPECT_EQ(server_->kill_now(), 128 + SIGKILL);
  // The workers keep running their runs (their RPCs wait for the server); restart it on the
  // same address.
  start({"--lease-ttl", "20"}, port);
  for (const auto id : {a, b}) EXPECT_EQ(wait_run(id, finished).value("state", ""), "succeeded");
  server_->stop();
  EXPECT_EQ(stored_jobs({a, b}), before) << "the same jobs";
  for (const auto id : {a, b}) {
    const auto jobs =
        wait_jobs(id, [](const auto& j) { return j.size() == 1 && !job_alive(j[0]); });
    ASSERT_EQ(jobs.size(), 1u) << "no second sbatch for run " << id;
    EXPECT_EQ(jobs[0].job_id, before.at(id));
    EXPECT_EQ(jobs[0].state, "COMPLETED");
  }
  EXPECT_NE(slurp(logs_.back().second).find("re-attached to Slurm jobs"), std::string::npos);
}

// The pid of the worker process running a run: this binary with `worker --server ADDRESS
// ... --run ID`.
pid_t worker_pid(const std::string& address, std::int64_t run_id) {
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    const std::string name = entry.path().filename();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(entry.path() / "cmdline");
    std::string cmdline((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::vector<std::string> args;
    std::stringstream ss(cmdline);
    for (std::string a; std::getline(ss, a, '\0');) args.push_back(a);
    if (args.size() < 4 || args[1] != "worker" || args[3] != address) continue;
    for (std::size_t i = 0; i + 1 < args.size(); ++i) {
      if (args[i] == "--run" && args[i + 1] == std::to_string(run_id)) return std::stoi(name);
    }
  }
  return -1;
}

TEST_F(SlurmExecutorTest, KilledWorkerLeaseExpiresAndTheRunIsRetried) {
  start({"--lease-ttl", "3"});
  // The worker must still be running when it is killed: progress first shows at the worker's
  // first lease renewal (about 1 s into the slow run), so the kill lands mid-run.
  const auto id = submit(slow_f11()).at(0);
  wait_run(id, [](const json& r) { return running(r) && r.value("progress", 0.0) > 0.02; });
  const pid_t pid = worker_pid(server_->address(), id);
  ASSERT_GT(pid, 0) << "no worker process for run " << id;
  const std::string first_job = jobs_of_run(id, data_dir()).at(0).job_id;
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  const json done = wait_run(id, finished);
  EXPECT_EQ(done.value("state", ""), "succeeded") << done.dump();
  const auto jobs = wait_jobs(id, [](const auto& j) { return j.size() == 2 && !job_alive(j[1]); });
  ASSERT_EQ(jobs.size(), 2u) << "a second job after the lease expired";
  EXPECT_EQ(jobs[0].job_id, first_job);
  EXPECT_EQ(jobs[0].state, "FAILED");
  EXPECT_EQ(jobs[1].state, "COMPLETED");
  server_->stop();
  server::Store store(data_dir());
  const auto run = store.get_run(id);
  EXPECT_EQ(run->attempts, 2);
  EXPECT_EQ(run->executor_job, jobs[1].job_id);
}

TEST_F(SlurmExecutorTest, TokenAndTlsReachTheWorkers) {
  // The deployment of docs/slurm.md on one machine: a token file and TLS with a self-signed
  // certificate; the jobs' workers get --token-file and --tls-ca (the server's certificate).
  const auto cert = temp_path() / "cert.pem";
  const auto key = temp_path() / "key.pem";
  const auto made = testing::run_process(
      "/usr/bin/openssl",
      {"req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
       "-keyout", key.string(), "-out", cert.string(), "-days", "2", "-subj", "/CN=localhost",
       "-addext", "subjectAltName=IP:127.0.0.1,DNS:localhost"});
  ASSERT_EQ(made.exit_code, 0) << made.err;
  const std::string token = "slurm-test-token-0123456789abcdef";
  const auto token_file = temp_path() / "token";
  std::ofstream(token_file) << token << "\n";
  start({"--auth-token-file", token_file.string(), "--tls-cert", cert.string(), "--tls-key",
         key.string()});
  cli_globals_ = {"--token-file", token_file.string(), "--tls-ca", cert.string()};
  const auto id = submit(f11_spec()).at(0);
  const json run = wait_run(id, finished);
  EXPECT_EQ(run.value("state", ""), "succeeded") << run.dump();
  const auto jobs = wait_jobs(id, [](const auto& j) { return j.size() == 1 && !job_alive(j[0]); });
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].state, "COMPLETED");
  // The token travels as a file name, never on a command line or in the job's output.
  const auto shown =
      testing::run_process("/usr/bin/scontrol", {"--oneliner", "show", "job", jobs[0].job_id});
  EXPECT_EQ(shown.out.find(token), std::string::npos);
  EXPECT_EQ(slurp(data_dir() / "logs" / ("slurm-" + jobs[0].job_id + ".out")).find(token),
            std::string::npos);
}

TEST_F(SlurmExecutorTest, OptionsAreCheckedAgainstSlurm) {
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases{
      {{"--slurm-partition", "no-such-partition"}, "no partition 'no-such-partition'"},
      {{"--slurm-cpus", std::to_string(node_cpus() + 1)},
       "slurm-cpus = " + std::to_string(node_cpus() + 1)},
      {{"--slurm-time", "1h"}, "slurm-time"},
  };
  for (const auto& c : cases) {
    std::vector<std::string> args = slurm_args(c.args);
    for (auto& a : args) {
      if (a == "127.0.0.1:{port}") a = "127.0.0.1:0";
    }
    const auto r = testing::run_process(testing::project_binary("basintwin-server"), args);
    EXPECT_NE(r.exit_code, 0) << c.message;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
  }
}

// A tank run with 2 ranks is one Slurm job of 2 tasks (--ntasks 2, one CPU each) whose worker
// starts the solver with mpirun on the job's own allocation (no --oversubscribe, which it
// needs only outside a job); its channels come back as any run's. A run asking for more ranks than
// a node has CPUs fails at once, naming the field (its job would pend forever). The coarse F14 tank
// (M20H2, 880 cells), 15 s to the group's focus: about 15 s of two cores here (much more wall time
// on a loaded machine: MPI ranks wait for each other by spinning).
TEST_F(SlurmExecutorTest, TankRunIsOneJobOfItsRanks) {
  ASSERT_TRUE(std::filesystem::exists("/usr/bin/interIsoFoam"))
      << "OpenFOAM is not installed (scripts/dev installs the Debian package openfoam)";
  ASSERT_GE(node_cpus(), 2) << "the 2-rank tank needs a node of 2 CPUs";
  start();
  constexpr double kDuration = 15.0;
  const json spec = tank_spec(kDuration, 2);
  const auto id = submit(spec).at(0);
  const std::string out = expect_tank_job(id, 2, 300s);
  ASSERT_FALSE(HasFailure()) << out;

  const auto series = temp_path() / "tank.csv";
  cli({"series", std::to_string(id), "--out", series.string()});
  const auto columns = read_csv(series);
  ASSERT_EQ(columns.count("eta.WG9"), 1u);
  ASSERT_EQ(columns.count("paddle.stroke"), 1u);
  const auto& eta = columns.at("eta.WG9");
  const auto& stroke = columns.at("paddle.stroke");
  const double rate = spec.value("output_rate_hz", 0.0);
  ASSERT_GT(rate, 0.0) << spec.dump();
  EXPECT_EQ(eta.size(), static_cast<std::size_t>(std::lround(kDuration * rate)) + 1);
  double max_eta = 0.0, max_stroke = 0.0;
  for (double v : eta) max_eta = std::max(max_eta, std::abs(v));
  for (double v : stroke) max_stroke = std::max(max_stroke, std::abs(v));
  // The flap moves and the group reaches WG9 (6.98 m from the flap, 0.75 m before the focus):
  // the engine's crest there is 0.26 m and the coarse tank's lower (0.17 m at M40H4,
  // docs/cfd.md); a tank that blew up, stayed still or read its gauges wrongly is far off.
  EXPECT_GT(max_stroke, 0.05);
  EXPECT_GT(max_eta, 0.05);
  EXPECT_LT(max_eta, 0.4);

  // More ranks than one node's CPUs: FAILED without a job.
  const auto too_many = submit(tank_spec(kDuration, node_cpus() + 1)).at(0);
  const json failed = wait_run(too_many, finished, 30s);
  EXPECT_EQ(failed.value("state", ""), "failed");
  EXPECT_NE(failed.value("error", "").find("solver.ranks = " + std::to_string(node_cpus() + 1)),
            std::string::npos)
      << failed.dump();
  EXPECT_TRUE(jobs_of_run(too_many, data_dir()).empty());
}

// The acceptance for the 3D tank: a coarse 3D F14s run through Slurm with 2 ranks (a
// short window) is one job of 2 tasks whose worker runs the 3D tank's solver with mpirun on the
// job's allocation, and its channels come back as any run's. 10 s to the group's focus on the
// coarse 3D mesh: about 10 s of CPU serially (4.9-5.3 us per cell-step, docs/cfd.md); its
// wall time on this loaded machine is in docs/slurm.md.
TEST_F(SlurmExecutorTest, TankRun3dSpreadSeaIsOneJobOfTwoRanks) {
  ASSERT_TRUE(std::filesystem::exists("/usr/bin/interIsoFoam"))
      << "OpenFOAM is not installed (scripts/dev installs the Debian package openfoam)";
  ASSERT_GE(node_cpus(), 2) << "the 2-rank tank needs a node of 2 CPUs";
  start();
  constexpr double kDuration = 10.0;
  const json spec = tank3d_spec(kDuration, 2);
  const auto id = submit(spec).at(0);
  const std::string out = expect_tank_job(id, 2, 600s);
  ASSERT_FALSE(HasFailure()) << out;
  // The worker ran the 3D tank (its log line names it and the mesh's three directions).
  EXPECT_NE(out.find("3D, moving flap, M10H2, 2 ranks"), std::string::npos) << out;
  EXPECT_NE(out.find("(24 x 10 x 18)"), std::string::npos) << out;
  // The parallel 3D moving flap's solver runs from processor0 (docs/cfd.md, "The 3D tank").
  EXPECT_NE(out.find("(in processor0)"), std::string::npos) << out;

  const auto series = temp_path() / "tank3d.csv";
  cli({"series", std::to_string(id), "--out", series.string()});
  const auto columns = read_csv(series);
  for (const char* c : {"eta.WG9", "eta.WG4", "paddle.stroke"})
    ASSERT_EQ(columns.count(c), 1u) << c;
  const auto& wg9 = columns.at("eta.WG9");
  const auto& wg4 = columns.at("eta.WG4");
  const double rate = spec.value("output_rate_hz", 0.0);
  ASSERT_GT(rate, 0.0) << spec.dump();
  EXPECT_EQ(wg9.size(), static_cast<std::size_t>(std::lround(kDuration * rate)) + 1);
  double max9 = 0.0, max4 = 0.0, apart = 0.0, max_stroke = 0.0;
  for (std::size_t i = 0; i < wg9.size() && i < wg4.size(); ++i) {
    max9 = std::max(max9, std::abs(wg9[i]));
    max4 = std::max(max4, std::abs(wg4[i]));
    apart = std::max(apart, std::abs(wg9[i] - wg4[i]));
  }
  for (double v : columns.at("paddle.stroke")) max_stroke = std::max(max_stroke, std::abs(v));
  // The snake moves and the group reaches both gauges: the engine's crest near the focus is
  // 0.26 m and this coarse mesh's lower (0.13-0.14 m in the columns next to WG4 at aspect 2,
  // measured serially); a tank that blew up, stayed still or read its gauges wrongly is far
  // off. The two gauges at one x but different y read different records (3.8 and 2.2 m off
  // the focus's y: 0.10 against 0.13 m at their largest at aspect 2), which a 2D flume cannot.
  EXPECT_GT(max_stroke, 0.05);
  EXPECT_GT(max9, 0.03);
  EXPECT_LT(max9, 0.4);
  EXPECT_GT(max4, 0.03);
  EXPECT_LT(max4, 0.4);
  EXPECT_GT(apart, 0.01);
}

}  // namespace
}  // namespace basintwin
