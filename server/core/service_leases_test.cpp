// The service core's worker-lease calls with no network, on a real store, over a recording
// run backend (a RunExecutor double that runs nothing and notes what the core asks of it):
// a leased pair completes and is decomposed, progress and state changes are published, the
// reaper requeues expired leases and tells the backend, bounded attempts, give-back, errors
// naming the field, and leases kept across a restart.
#include <gtest/gtest.h>

#include <mutex>
#include <thread>

#include "server/core/service.hpp"
#include "server/core/test_doubles.hpp"
#include "tests/testing/temp_dir.hpp"
#include "tests/testing/wait.hpp"

namespace basintwin::server {
namespace {

using namespace std::chrono_literals;
using basintwin::testing::TempDirTest;
using basintwin::testing::wait_until;
using testing::HalfSumAnalyzer;
using testing::SineEngine;

// Runs nothing: records the core's calls.
class RecordingExecutor final : public RunExecutor {
 public:
  struct Calls {
    std::mutex mutex;
    int recovered = 0;
    std::vector<std::int64_t> enqueued;
    std::vector<std::int64_t> cancelled;
  };
  explicit RecordingExecutor(Calls& calls) : calls_(calls) {}
  int recover() override {
    std::lock_guard lock(calls_.mutex);
    ++calls_.recovered;
    return 0;
  }
  void enqueue(std::int64_t run_id) override {
    std::lock_guard lock(calls_.mutex);
    calls_.enqueued.push_back(run_id);
  }
  bool request_cancel(std::int64_t run_id) override {
    std::lock_guard lock(calls_.mutex);
    calls_.cancelled.push_back(run_id);
    return false;
  }
  void shutdown(std::chrono::milliseconds) override {}
  int running_count() const override { return 0; }

 private:
  Calls& calls_;
};

const char* const kSpec =
    R"({"name":"F11","wave":{"focus_amplitude":0.05,"tp":1.0},"duration":1.0,"dt":0.01})";

class ServiceLeasesTest : public TempDirTest {
 protected:
  std::unique_ptr<ServiceCore> make_core(ServiceOptions options = {},
                                         std::chrono::milliseconds reap_interval = 20ms) {
    options.lease.reap_interval = reap_interval;
    auto core = std::make_unique<ServiceCore>(
        temp_path() / "data", engine_, analyzer_,
        [this](Store&, RunEngine&, RunExecutor::RunListener) {
          return std::make_unique<RecordingExecutor>(calls_);
        },
        options);
    core->start();
    return core;
  }
  // What a worker does: run the engine on the leased spec, stage, complete.
  RunRecord work(ServiceCore& core, const WorkerLease& lease) {
    RunContext context;
    context.report_progress = [](double) {};
    context.cancelled = [] { return false; };
    const RunOutput output = engine_.run(lease.run.spec_json, context);
    core.stage_channels(lease.run.id, lease.lease_id, output.channels);
    std::vector<std::string> names;
    for (const auto& channel : output.channels) names.push_back(channel.name);
    return core.complete_leased(lease.run.id, lease.lease_id, names, output.engine_version);
  }
  std::vector<std::int64_t> enqueued() {
    std::lock_guard lock(calls_.mutex);
    return calls_.enqueued;
  }

  SineEngine engine_;
  HalfSumAnalyzer analyzer_;
  RecordingExecutor::Calls calls_;
};

TEST_F(ServiceLeasesTest, ALeasedPairCompletesIsPublishedAndDecomposed) {
  auto core = make_core();
  EXPECT_EQ(calls_.recovered, 1);
  std::mutex mutex;
  std::vector<std::pair<std::int64_t, RunState>> events;
  auto subscription = core->watch_all(
      [&](const RunRecord& run) {
        std::lock_guard lock(mutex);
        events.emplace_back(run.id, run.state);
      },
      [](const BatchRecord&) {});
  const auto submitted = core->submit_pair({.base_specs_json = {kSpec}});
  ASSERT_EQ(submitted.runs.size(), 2u);
  EXPECT_EQ(enqueued(), (std::vector<std::int64_t>{submitted.runs[0].id, submitted.runs[1].id}));
  for (int i = 0; i < 2; ++i) {
    const auto lease = core->lease_run(std::nullopt, "test pid 1", std::nullopt);
    ASSERT_TRUE(lease.has_value());
    EXPECT_EQ(lease->ttl, 30s);  // the default
    EXPECT_EQ(lease->run.id, submitted.runs[i].id);
    const auto renewed = core->renew_lease(lease->run.id, lease->lease_id, 0.5);
    EXPECT_FALSE(renewed.cancelled);
    EXPECT_EQ(core->get_run(lease->run.id).progress, 0.5);
    EXPECT_EQ(work(*core, *lease).state, RunState::kSucceeded);
  }
  EXPECT_FALSE(core->lease_run(std::nullopt, "test pid 1", std::nullopt).has_value());
  ASSERT_TRUE(wait_until(
      [&] { return core->get_batch(submitted.batch.id).state == RunState::kSucceeded; }));
  EXPECT_EQ(core->get_decomposition(submitted.batch.id).state, DecompositionState::kSucceeded);
  std::lock_guard lock(mutex);
  const auto saw = [&](std::int64_t id, RunState state) {
    return std::find(events.begin(), events.end(), std::pair{id, state}) != events.end();
  };
  for (const auto& run : submitted.runs) {
    EXPECT_TRUE(saw(run.id, RunState::kQueued));
    EXPECT_TRUE(saw(run.id, RunState::kRunning));
    EXPECT_TRUE(saw(run.id, RunState::kSucceeded));
  }
}

TEST_F(ServiceLeasesTest, TheReaperRequeuesExpiredLeasesThenFailsAfterMaxAttempts) {
  ServiceOptions options;
  options.lease.min_ttl = 10ms;
  options.lease.max_attempts = 2;
  // The test runs the reaper's passes itself (reap_expired_leases, what its thread runs every
  // reap_interval; the thread would wait an hour here), so that each check below follows a
  // finished pass instead of a pause.
  auto core = make_core(options, 1h);
  const auto id = core->submit_run({.spec_json = kSpec}).runs[0].id;
  const auto first = core->lease_run(id, "w pid 1", 50ms);
  ASSERT_TRUE(first.has_value());
  ASSERT_TRUE(wait_until([&] { return core->reap_expired_leases() == 1; }));  // after 50 ms
  // Published QUEUED first, then handed to the backend.
  EXPECT_EQ(core->get_run(id).state, RunState::kQueued);
  EXPECT_EQ(enqueued(), (std::vector<std::int64_t>{id, id}));  // submitted, requeued
  const auto second = core->lease_run(std::nullopt, "w pid 2", 50ms);
  ASSERT_TRUE(second.has_value());
  EXPECT_EQ(second->run.attempts, 2);
  ASSERT_TRUE(wait_until([&] { return core->reap_expired_leases() == 1; }));
  EXPECT_EQ(core->get_run(id).state, RunState::kFailed);
  EXPECT_EQ(core->reap_expired_leases(), 0);  // nothing left to end
  EXPECT_EQ(enqueued().size(), 2u);           // and, both passes done, not queued again
  EXPECT_NE(core->get_run(id).error.find("started 2 times"), std::string::npos);
  // The late first worker is refused, naming the field.
  try {
    core->renew_lease(id, first->lease_id);
    FAIL() << "a stale lease was renewed";
  } catch (const ServiceError& e) {
    EXPECT_EQ(e.code(), ErrorCode::kFailedPrecondition);
    EXPECT_EQ(e.field(), "lease_id");
    EXPECT_NE(std::string(e.what()).find("run " + std::to_string(id)), std::string::npos)
        << e.what();
  }
}

TEST_F(ServiceLeasesTest, GiveBackRequeuesAndBadRequestsNameTheField) {
  auto core = make_core();
  const auto id = core->submit_run({.spec_json = kSpec}).runs[0].id;
  try {
    core->lease_run(id, "w", 500ms);
    FAIL() << "a TTL below the minimum was granted";
  } catch (const ServiceError& e) {
    EXPECT_EQ(e.field(), "lease_ttl_s");
    EXPECT_NE(std::string(e.what()).find("lease_ttl_s = 0.5"), std::string::npos) << e.what();
  }
  const auto lease = core->lease_run(id, "w", std::nullopt);
  ASSERT_TRUE(lease.has_value());
  try {
    core->lease_run(id, "w", std::nullopt);
    FAIL() << "a RUNNING run was leased";
  } catch (const ServiceError& e) {
    EXPECT_EQ(e.code(), ErrorCode::kFailedPrecondition);
    EXPECT_NE(std::string(e.what()).find("RUNNING"), std::string::npos) << e.what();
  }
  try {
    core->fail_leased(id, lease->lease_id, "", false);
    FAIL() << "a failure without a reason was stored";
  } catch (const ServiceError& e) {
    EXPECT_EQ(e.field(), "error");
  }
  EXPECT_EQ(core->fail_leased(id, lease->lease_id, "", true).state, RunState::kQueued);
  EXPECT_EQ(enqueued(), (std::vector<std::int64_t>{id, id}));
  // Cancel reaches the backend and a renewing worker.
  const auto again = core->lease_run(id, "w", std::nullopt);
  ASSERT_TRUE(again.has_value());
  core->cancel_run(id);
  {
    std::lock_guard lock(calls_.mutex);
    EXPECT_EQ(calls_.cancelled, std::vector<std::int64_t>{id});
  }
  EXPECT_TRUE(core->renew_lease(id, again->lease_id, 0.3).cancelled);
  EXPECT_EQ(core->get_run(id).state, RunState::kCancelled);
}

TEST_F(ServiceLeasesTest, LeasesSurviveARestart) {
  std::int64_t id = 0;
  WorkerLease lease;
  {
    auto core = make_core();
    id = core->submit_run({.spec_json = kSpec}).runs[0].id;
    lease = *core->lease_run(id, "w", 2s);
    core->shutdown(0ms);
  }
  calls_.enqueued.clear();
  std::this_thread::sleep_for(100ms);
  auto core = make_core();
  const auto run = core->get_run(id);
  EXPECT_EQ(run.state, RunState::kRunning);
  EXPECT_GT(*run.lease_expires_at, lease.expires_at);  // its TTL again, from the restart
  EXPECT_TRUE(enqueued().empty());
  EXPECT_EQ(work(*core, lease).state, RunState::kSucceeded);
  EXPECT_EQ(core->get_run(id).attempts, 1);
}

}  // namespace
}  // namespace basintwin::server
