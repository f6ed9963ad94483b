// The executor on a real store with the deterministic SineEngine (server/core/
// test_doubles.hpp): runs complete with the engine's exact output, progress is throttled,
// failures and cancellations are recorded without stopping the pool, N workers run in
// parallel, interrupted runs are requeued at start-up and by a drain.
#include "server/executor/executor.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "server/core/test_doubles.hpp"
#include "tests/testing/temp_dir.hpp"
#include "tests/testing/wait.hpp"

namespace basintwin::server {
namespace {

using namespace std::chrono_literals;
using basintwin::testing::TempDirTest;
using basintwin::testing::wait_until;
using testing::SineEngine;

// Long enough for a loaded 2-core machine; the tests wait on states, never on wall time.
constexpr auto kWaitLimit = 30s;

class ExecutorTest : public TempDirTest {
 protected:
  std::int64_t submit(const nlohmann::json& spec = nlohmann::json::object()) {
    NewRun run;
    run.case_name = spec.value("name", "test");
    run.spec_json = spec.dump();
    run.spec_hash = "h";
    run.engine_version = engine_.version();
    NewBatch batch;
    batch.phases_deg = {0};
    return store_.create_batch(batch, {run})->run_ids.at(0);
  }
  RunState state(std::int64_t id) { return store_.get_run(id)->state; }
  LocalRunExecutor::RunListener record_events() {
    return [this](const RunRecord& run) {
      std::lock_guard lock(events_mutex_);
      events_.push_back(run);
    };
  }
  std::vector<RunRecord> events_for(std::int64_t id) {
    std::lock_guard lock(events_mutex_);
    std::vector<RunRecord> out;
    for (const auto& event : events_) {
      if (event.id == id) out.push_back(event);
    }
    return out;
  }

  Store store_{temp_path()};
  SineEngine engine_;
  std::mutex events_mutex_;
  std::vector<RunRecord> events_;
};

TEST_F(ExecutorTest, RunsQueuedRunsAndStoresTheEngineOutputExactly) {
  const auto a = submit({{"wave", {{"focus_amplitude", 0.05}, {"tp", 1.0}}}});
  const auto b = submit({{"wave", {{"focus_amplitude", 0.08}, {"tp", 1.5}, {"phase_deg", 180}}}});
  LocalRunExecutor executor(store_, engine_, {}, record_events());
  executor.recover();
  ASSERT_TRUE(wait_until([&] { return state(a) == RunState::kSucceeded; }));
  ASSERT_TRUE(wait_until([&] { return state(b) == RunState::kSucceeded; }));

  // The stored channel is bit for bit what the engine computes for that spec.
  SineEngine reference;
  RunContext context{[](double) {}, [] { return false; }};
  const auto expected = reference.run(store_.get_run(b)->spec_json, context).channels.at(0);
  const auto stored = store_.read_channel({ChannelOwnerKind::kRun, b}, "eta.WG1");
  ASSERT_TRUE(stored.has_value());
  ASSERT_EQ(stored->values.size(), expected.values.size());
  for (std::size_t i = 0; i < expected.values.size(); ++i) {
    ASSERT_EQ(std::bit_cast<std::uint64_t>(stored->values[i]),
              std::bit_cast<std::uint64_t>(expected.values[i]));
  }
  const auto run = store_.get_run(b);
  EXPECT_EQ(run->progress, 1.0);
  EXPECT_TRUE(run->started_at.has_value());
  EXPECT_TRUE(run->finished_at.has_value());
  // The listener runs just after the store commits, so wait for it too.
  ASSERT_TRUE(wait_until([&] {
    const auto seen = events_for(b);
    return !seen.empty() && seen.back().state == RunState::kSucceeded;
  }));
  const auto events = events_for(b);
  EXPECT_EQ(events.front().state, RunState::kRunning);
  EXPECT_EQ(events.back().state, RunState::kSucceeded);
}

TEST_F(ExecutorTest, ProgressIsThrottledAndMonotonic) {
  // 2001 progress reports over about 0.4 s of wall time; with a 20 ms interval and 5 %
  // steps at most 1 / 0.05 = 20 updates can be stored, plus the start and the end event.
  constexpr double kStep = 0.05;
  const auto id = submit({{"duration", 2.0}, {"dt", 0.001}, {"step_sleep_us", 200}});
  LocalRunExecutor executor(store_, engine_,
                            {.workers = 1, .progress_interval = 20ms, .progress_step = kStep},
                            record_events());
  executor.recover();
  ASSERT_TRUE(wait_until([&] {
    const auto seen = events_for(id);
    return !seen.empty() && seen.back().state == RunState::kSucceeded;
  }));
  const auto events = events_for(id);
  int progress_events = 0;
  double last = 0.0;
  for (const auto& event : events) {
    if (event.state != RunState::kRunning || event.progress == 0.0) continue;
    ++progress_events;
    EXPECT_GE(event.progress - last, kStep - 1e-12) << "an update smaller than the step";
    last = event.progress;
  }
  EXPECT_GE(progress_events, 2) << "progress was never published while running";
  EXPECT_LE(progress_events, static_cast<int>(1.0 / kStep));
}

TEST_F(ExecutorTest, AThrowingRunFailsWithItsMessageAndThePoolCarriesOn) {
  const auto failing = submit({{"fail", "mooring line ML3 went slack at t = 1.0 s"}});
  const auto weird = submit({{"throw_int", true}});
  const auto fine = submit({{"wave", {{"focus_amplitude", 0.02}}}});
  LocalRunExecutor executor(store_, engine_, {.workers = 1}, record_events());
  executor.recover();
  ASSERT_TRUE(wait_until([&] { return state(fine) == RunState::kSucceeded; }));
  ASSERT_TRUE(wait_until([&] { return state(weird) == RunState::kFailed; }));
  const auto run = store_.get_run(failing);
  EXPECT_EQ(run->state, RunState::kFailed);
  EXPECT_EQ(run->error, "mooring line ML3 went slack at t = 1.0 s");
  EXPECT_TRUE(store_.list_channels({ChannelOwnerKind::kRun, failing}).empty());
  EXPECT_NE(store_.get_run(weird)->error.find("not a std::exception"), std::string::npos);
}

TEST_F(ExecutorTest, ACancelledRunStopsAndIsCancelled) {
  const auto id = submit({{"block", true}});
  const auto next = submit();
  LocalRunExecutor executor(store_, engine_, {.workers = 1}, record_events());
  executor.recover();
  ASSERT_TRUE(wait_until([&] { return state(id) == RunState::kRunning; }));
  ASSERT_TRUE(wait_until([&] { return executor.request_cancel(id); }));
  ASSERT_TRUE(wait_until([&] { return state(id) == RunState::kCancelled; }));
  EXPECT_TRUE(store_.list_channels({ChannelOwnerKind::kRun, id}).empty());
  ASSERT_TRUE(wait_until([&] { return state(next) == RunState::kSucceeded; }))
      << "the worker was not released";
  ASSERT_TRUE(wait_until([&] { return executor.running_count() == 0; }));
  EXPECT_FALSE(executor.request_cancel(next)) << "cancelled a run that is not running";
}

TEST_F(ExecutorTest, ARunPastItsTimeLimitFailsNamingTheLimitAndThePoolCarriesOn) {
  const auto stuck = submit({{"block", true}});  // runs until cancelled
  const auto next = submit();
  LocalRunExecutor executor(store_, engine_, {.workers = 1, .run_time_limit = 300ms},
                            record_events());
  executor.recover();
  ASSERT_TRUE(wait_until([&] { return state(stuck) == RunState::kFailed; }));
  const auto run = store_.get_run(stuck);
  EXPECT_EQ(run->error,
            "the run exceeded its wall-time limit of 0.3 s (serve --run-time-limit) and was "
            "stopped");
  EXPECT_TRUE(store_.list_channels({ChannelOwnerKind::kRun, stuck}).empty());
  ASSERT_TRUE(wait_until([&] { return state(next) == RunState::kSucceeded; }));
}

TEST_F(ExecutorTest, WorkersRunInParallel) {
  // Both runs must be inside the engine at the same time to pass the barrier.
  std::mutex mutex;
  std::condition_variable arrived;
  int inside = 0;
  bool both = false;
  engine_.on_start = [&](const std::string&) {
    std::unique_lock lock(mutex);
    ++inside;
    arrived.notify_all();
    both = arrived.wait_for(lock, kWaitLimit, [&] { return inside >= 2; }) || both;
  };
  const auto a = submit();
  const auto b = submit();
  LocalRunExecutor executor(store_, engine_, {.workers = 2}, {});
  executor.recover();
  ASSERT_TRUE(wait_until([&] { return state(a) == RunState::kSucceeded; }));
  ASSERT_TRUE(wait_until([&] { return state(b) == RunState::kSucceeded; }));
  EXPECT_TRUE(both);
}

TEST_F(ExecutorTest, RunsLeftRunningByACrashRunAgainAtStart) {
  const auto id = submit({{"wave", {{"focus_amplitude", 0.03}}}});
  ASSERT_TRUE(store_.mark_running(id));  // as if the previous process died mid-run
  LocalRunExecutor executor(store_, engine_, {}, {});
  EXPECT_EQ(executor.recover(), 1);
  ASSERT_TRUE(wait_until([&] { return state(id) == RunState::kSucceeded; }));
  EXPECT_EQ(engine_.runs_started.load(), 1);
}

TEST_F(ExecutorTest, DrainInterruptsRunsPastTheGraceAndRequeuesThem) {
  const auto blocked = submit({{"block", true}});
  const auto waiting = submit();
  {
    LocalRunExecutor executor(store_, engine_, {.workers = 1}, {});
    executor.recover();
    ASSERT_TRUE(wait_until([&] { return state(blocked) == RunState::kRunning; }));
    executor.shutdown(50ms);
    EXPECT_EQ(executor.running_count(), 0);
    executor.enqueue(waiting);  // ignored after shutdown
  }
  EXPECT_EQ(state(blocked), RunState::kQueued) << "interrupted by the drain, not failed";
  EXPECT_EQ(state(waiting), RunState::kQueued);
  EXPECT_EQ(engine_.runs_started.load(), 1);
}

TEST(ExecutorOptionsTest, DefaultsAreValidAndBadValuesNameTheField) {
  EXPECT_NO_THROW(validate(ExecutorOptions{}));
  try {
    validate(ExecutorOptions{.workers = 0});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("workers = 0"), std::string::npos) << e.what();
  }
  EXPECT_THROW(validate(ExecutorOptions{.progress_step = 0.0}), std::invalid_argument);
  EXPECT_THROW(validate(ExecutorOptions{.run_time_limit = -1ms}), std::invalid_argument);
}

}  // namespace
}  // namespace basintwin::server
