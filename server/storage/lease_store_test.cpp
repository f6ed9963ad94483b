// Worker leases in the SQLite store (schema version 2) on a real database file: lease,
// renew, staged upload, complete, fail, give back, expiry with bounded attempts, refusal of
// stale leases on every call, renewal at start-up, executor job ids, and the in-place
// migration of a version-1 database file.
#include <gtest/gtest.h>

#include <bit>
#include <thread>

#include "server/storage/schema.hpp"
#include "server/storage/sqlite.hpp"
#include "server/storage/store.hpp"
#include "tests/testing/temp_dir.hpp"

namespace basintwin::server {
namespace {

using basintwin::testing::TempDirTest;
using namespace std::chrono_literals;

constexpr std::int64_t kUnlimited = std::int64_t{1} << 40;

class LeaseStoreTest : public TempDirTest {
 protected:
  // A batch of `count` single QUEUED runs; returns their ids.
  std::vector<std::int64_t> queue_runs(Store& store, int count) {
    std::vector<NewRun> runs;
    for (int i = 0; i < count; ++i) {
      NewRun run;
      run.group_index = 0;
      run.case_name = "F11";
      run.spec_json = "{\"i\":" + std::to_string(i) + "}";
      run.spec_hash = "h" + std::to_string(i);
      run.engine_version = "engine-1";
      runs.push_back(run);
    }
    NewBatch batch;
    batch.kind = BatchKind::kSingle;
    batch.phases_deg = {0};
    batch.group_count = count;
    return store.create_batch(batch, runs)->run_ids;
  }

  static Channel ramp(const std::string& name, std::size_t n, double scale = 1.0) {
    Channel channel{name, 0.25, 0.005, {}};
    for (std::size_t i = 0; i < n; ++i) channel.values.push_back(scale * (0.1 + 1e-3 * i));
    return channel;
  }
};

TEST_F(LeaseStoreTest, LeasesTheNextQueuedRunInIdOrderAndCountsAttempts) {
  Store store(temp_path());
  const auto ids = queue_runs(store, 3);
  const auto first = store.lease_run(std::nullopt, "host-a pid 1", 30s);
  ASSERT_EQ(first.status, LeaseOffer::Status::kLeased);
  EXPECT_EQ(first.grant.run.id, ids[0]);
  EXPECT_EQ(first.grant.run.state, RunState::kRunning);
  EXPECT_EQ(first.grant.run.attempts, 1);
  EXPECT_EQ(first.grant.run.lease_worker, "host-a pid 1");
  EXPECT_EQ(first.grant.run.lease_id, first.grant.lease_id);
  EXPECT_EQ(first.grant.lease_id.size(), 32u);
  EXPECT_NEAR(static_cast<double>(first.grant.expires_at - now_ms()), 30000.0, 1000.0);

  // A given run id, out of order.
  const auto third = store.lease_run(ids[2], "host-b pid 2", 30s);
  ASSERT_EQ(third.status, LeaseOffer::Status::kLeased);
  EXPECT_EQ(third.grant.run.id, ids[2]);
  EXPECT_NE(third.grant.lease_id, first.grant.lease_id);
  // Not QUEUED any more; unknown.
  EXPECT_EQ(store.lease_run(ids[2], "w", 30s).status, LeaseOffer::Status::kNotQueued);
  EXPECT_EQ(store.lease_run(ids[2], "w", 30s).state, RunState::kRunning);
  EXPECT_EQ(store.lease_run(9999, "w", 30s).status, LeaseOffer::Status::kNoSuchRun);
  EXPECT_EQ(store.lease_run(std::nullopt, "w", 30s).grant.run.id, ids[1]);
  EXPECT_EQ(store.lease_run(std::nullopt, "w", 30s).status, LeaseOffer::Status::kNothingQueued);
  EXPECT_EQ(store.count_leased(), 3);
}

TEST_F(LeaseStoreTest, RenewExtendsTheLeaseAndStoresProgress) {
  Store store(temp_path());
  const auto id = queue_runs(store, 1)[0];
  const auto lease = store.lease_run(id, "w", 2s).grant;
  std::this_thread::sleep_for(50ms);
  const auto reply = store.renew_lease(id, lease.lease_id, 0.4);
  ASSERT_EQ(reply.status, LeaseStatus::kHeld) << reply.reason;
  EXPECT_GT(reply.expires_at, lease.expires_at);
  EXPECT_EQ(store.get_run(id)->progress, 0.4);
  EXPECT_EQ(*store.get_run(id)->lease_expires_at, reply.expires_at);
  // Without progress the progress stays.
  ASSERT_EQ(store.renew_lease(id, lease.lease_id).status, LeaseStatus::kHeld);
  EXPECT_EQ(store.get_run(id)->progress, 0.4);
}

// The lease calls that change a run return it as stored (UPDATE ... RETURNING), each one
// version newer, so the core publishes them without reading the run again.
TEST_F(LeaseStoreTest, LeaseCallsReturnTheRunAsStoredOneVersionNewerEachTime) {
  Store store(temp_path());
  const auto ids = queue_runs(store, 2);
  const auto same_as_stored = [&](const RunRecord& run) {
    const auto stored = store.get_run(run.id);
    EXPECT_EQ(run.version, stored->version);
    EXPECT_EQ(run.state, stored->state);
    EXPECT_EQ(run.progress, stored->progress);
    EXPECT_EQ(run.lease_id, stored->lease_id);
    EXPECT_EQ(run.lease_expires_at, stored->lease_expires_at);
    EXPECT_EQ(run.attempts, stored->attempts);
    EXPECT_EQ(run.error, stored->error);
  };
  const auto offer = store.lease_run(ids[0], "w", 30s);
  ASSERT_EQ(offer.status, LeaseOffer::Status::kLeased);
  EXPECT_EQ(offer.grant.run.version, 2);
  same_as_stored(offer.grant.run);
  const auto renewed = store.renew_lease(ids[0], offer.grant.lease_id, 0.5);
  ASSERT_TRUE(renewed.run.has_value());
  EXPECT_EQ(renewed.run->version, 3);
  EXPECT_EQ(renewed.run->progress, 0.5);
  EXPECT_EQ(*renewed.run->lease_expires_at, renewed.expires_at);
  same_as_stored(*renewed.run);
  ASSERT_EQ(
      store.stage_channels(ids[0], offer.grant.lease_id, {ramp("eta.WG1", 5)}, kUnlimited).status,
      LeaseStatus::kHeld);
  EXPECT_EQ(store.get_run(ids[0])->version, 3) << "staging does not change the run's row";
  const auto done = store.complete_leased(ids[0], offer.grant.lease_id, {"eta.WG1"}, "e2");
  ASSERT_TRUE(done.run.has_value());
  EXPECT_EQ(done.run->state, RunState::kSucceeded);
  EXPECT_EQ(done.run->version, 4);
  same_as_stored(*done.run);
  EXPECT_FALSE(store.renew_lease(ids[0], offer.grant.lease_id).run.has_value())
      << "a refused call returns no run";

  const auto second = store.lease_run(ids[1], "w", 30s).grant;
  const auto back = store.fail_leased(ids[1], second.lease_id, "", true, 3);
  ASSERT_TRUE(back.run.has_value());
  EXPECT_EQ(back.run->state, RunState::kQueued);
  EXPECT_EQ(back.run->version, 3);
  same_as_stored(*back.run);
  const auto again = store.lease_run(ids[1], "w", 1s).grant;
  const auto expired = store.expire_leases(again.expires_at, 3);
  ASSERT_EQ(expired.size(), 1u);
  ASSERT_TRUE(expired[0].run.has_value());
  EXPECT_EQ(expired[0].run->state, RunState::kQueued);
  EXPECT_EQ(expired[0].run->version, 5);
  same_as_stored(*expired[0].run);
}

TEST_F(LeaseStoreTest, CompletionStoresTheStagedChannelsExactlyAsALocalRun) {
  Store store(temp_path(), StoreOptions{1000});
  const auto ids = queue_runs(store, 2);
  // The reference: the same channels stored by a local run.
  ASSERT_TRUE(store.mark_running(ids[0]));
  const std::vector<Channel> channels{ramp("eta.WG1", 2500), ramp("surge", 2500, -3.0)};
  ASSERT_TRUE(store.complete_run(ids[0], channels, "engine-2"));

  const auto lease = store.lease_run(ids[1], "w", 30s).grant;
  // Uploaded in two calls, the first one again (a retry replaces it).
  ASSERT_EQ(store.stage_channels(ids[1], lease.lease_id, {channels[0]}, kUnlimited).status,
            LeaseStatus::kHeld);
  ASSERT_EQ(store.stage_channels(ids[1], lease.lease_id, {channels[1]}, kUnlimited).status,
            LeaseStatus::kHeld);
  const auto again = store.stage_channels(ids[1], lease.lease_id, {channels[0]}, kUnlimited);
  ASSERT_EQ(again.status, LeaseStatus::kHeld);
  EXPECT_EQ(again.staged_samples, 5000);
  // Staged channels are not the run's until it completes.
  EXPECT_TRUE(store.list_channels({ChannelOwnerKind::kRun, ids[1]}).empty());
  // Naming a channel that was not uploaded is refused and changes nothing.
  const auto short_of_one =
      store.complete_leased(ids[1], lease.lease_id, {"eta.WG1", "surge", "heave"}, "engine-2");
  EXPECT_EQ(short_of_one.status, LeaseStatus::kRejected);
  EXPECT_NE(short_of_one.reason.find("heave"), std::string::npos) << short_of_one.reason;
  EXPECT_EQ(store.get_run(ids[1])->state, RunState::kRunning);

  const auto done = store.complete_leased(ids[1], lease.lease_id, {"eta.WG1", "surge"}, "engine-2");
  ASSERT_EQ(done.status, LeaseStatus::kHeld) << done.reason;
  const auto run = store.get_run(ids[1]);
  EXPECT_EQ(run->state, RunState::kSucceeded);
  EXPECT_EQ(run->progress, 1.0);
  EXPECT_EQ(run->engine_version, "engine-2");
  const auto local = store.list_channels({ChannelOwnerKind::kRun, ids[0]});
  const auto remote = store.list_channels({ChannelOwnerKind::kRun, ids[1]});
  ASSERT_EQ(remote.size(), local.size());
  for (std::size_t c = 0; c < local.size(); ++c) {
    EXPECT_EQ(remote[c].name, local[c].name);
    EXPECT_EQ(remote[c].checksum, local[c].checksum);
    EXPECT_EQ(remote[c].sample_count, local[c].sample_count);
    EXPECT_EQ(remote[c].chunk_count, local[c].chunk_count);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(remote[c].start_time),
              std::bit_cast<std::uint64_t>(local[c].start_time));
    EXPECT_EQ(std::bit_cast<std::uint64_t>(remote[c].dt),
              std::bit_cast<std::uint64_t>(local[c].dt));
    const auto a = store.read_channel({ChannelOwnerKind::kRun, ids[0]}, local[c].name)->values;
    const auto b = store.read_channel({ChannelOwnerKind::kRun, ids[1]}, local[c].name)->values;
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(std::bit_cast<std::uint64_t>(a[i]), std::bit_cast<std::uint64_t>(b[i])) << i;
    }
  }
  sqlite::Connection raw(store.database_path());
  EXPECT_EQ(raw.query_int("SELECT COUNT(*) FROM staged_channels"), 0);
  EXPECT_EQ(store.get_batch(run->batch_id)->state, RunState::kSucceeded);
}

TEST_F(LeaseStoreTest, StagingPastTheUploadLimitIsRejectedAndStagesNothing) {
  Store store(temp_path());
  const auto id = queue_runs(store, 1)[0];
  const auto lease = store.lease_run(id, "w", 30s).grant;
  ASSERT_EQ(store.stage_channels(id, lease.lease_id, {ramp("a", 600)}, 1000).status,
            LeaseStatus::kHeld);
  const auto refused = store.stage_channels(id, lease.lease_id, {ramp("b", 600)}, 1000);
  EXPECT_EQ(refused.status, LeaseStatus::kRejected);
  EXPECT_NE(refused.reason.find("1200"), std::string::npos) << refused.reason;
  EXPECT_NE(refused.reason.find("1000"), std::string::npos) << refused.reason;
  // Replacing "a" by a shorter "a" stays within the limit.
  EXPECT_EQ(store.stage_channels(id, lease.lease_id, {ramp("a", 300), ramp("b", 600)}, 1000).status,
            LeaseStatus::kHeld);
}

TEST_F(LeaseStoreTest, AStaleLeaseIsRefusedOnEveryCall) {
  Store store(temp_path());
  const auto id = queue_runs(store, 1)[0];
  const auto old_lease = store.lease_run(id, "w1", 30s).grant;
  // The lease expires (the reaper at a time past it) and another worker leases the run.
  const auto expired = store.expire_leases(old_lease.expires_at + 1, 3);
  ASSERT_EQ(expired.size(), 1u);
  EXPECT_TRUE(expired[0].requeued);
  const auto queued_again = store.renew_lease(id, old_lease.lease_id);
  EXPECT_EQ(queued_again.status, LeaseStatus::kLost);
  EXPECT_NE(queued_again.reason.find("queued again"), std::string::npos) << queued_again.reason;
  const auto new_lease = store.lease_run(std::nullopt, "w2", 30s).grant;
  ASSERT_EQ(new_lease.run.id, id);
  EXPECT_EQ(new_lease.run.attempts, 2);

  const std::string& stale = old_lease.lease_id;
  EXPECT_EQ(store.renew_lease(id, stale, 0.9).status, LeaseStatus::kLost);
  EXPECT_EQ(store.stage_channels(id, stale, {ramp("eta.WG1", 10)}, kUnlimited).status,
            LeaseStatus::kLost);
  EXPECT_EQ(store.complete_leased(id, stale, {}, "x").status, LeaseStatus::kLost);
  const auto fail = store.fail_leased(id, stale, "late", false, 3);
  EXPECT_EQ(fail.status, LeaseStatus::kLost);
  EXPECT_NE(fail.reason.find("newer lease"), std::string::npos) << fail.reason;
  EXPECT_EQ(store.fail_leased(id, "", "late", true, 3).status, LeaseStatus::kLost);
  // The late worker changed nothing.
  auto run = store.get_run(id);
  EXPECT_EQ(run->state, RunState::kRunning);
  EXPECT_EQ(run->progress, 0.0);
  EXPECT_EQ(run->lease_id, new_lease.lease_id);

  // Once the run succeeded under the new lease, even the new lease is refused.
  ASSERT_EQ(store.complete_leased(id, new_lease.lease_id, {}, "").status, LeaseStatus::kHeld);
  EXPECT_EQ(store.renew_lease(id, new_lease.lease_id).status, LeaseStatus::kLost);
  EXPECT_EQ(store.fail_leased(id, new_lease.lease_id, "x", false, 3).status, LeaseStatus::kLost);
  EXPECT_EQ(store.get_run(id)->state, RunState::kSucceeded);
}

TEST_F(LeaseStoreTest, AnExpiredButUnreapedLeaseIsRefused) {
  Store store(temp_path());
  const auto id = queue_runs(store, 1)[0];
  const auto lease = store.lease_run(id, "w", 1ms).grant;
  std::this_thread::sleep_for(20ms);
  const auto reply = store.renew_lease(id, lease.lease_id, 0.5);
  EXPECT_EQ(reply.status, LeaseStatus::kLost);
  EXPECT_NE(reply.reason.find("expired"), std::string::npos) << reply.reason;
  EXPECT_EQ(store.complete_leased(id, lease.lease_id, {}, "").status, LeaseStatus::kLost);
  EXPECT_EQ(store.get_run(id)->state, RunState::kRunning);
}

TEST_F(LeaseStoreTest, ACancelledRunTellsItsWorkerAndTakesNothingMore) {
  Store store(temp_path());
  const auto id = queue_runs(store, 1)[0];
  const auto lease = store.lease_run(id, "w", 30s).grant;
  ASSERT_EQ(store.stage_channels(id, lease.lease_id, {ramp("eta.WG1", 10)}, kUnlimited).status,
            LeaseStatus::kHeld);
  ASSERT_TRUE(store.cancel_run(id));
  EXPECT_EQ(store.renew_lease(id, lease.lease_id, 0.7).status, LeaseStatus::kCancelled);
  EXPECT_EQ(store.complete_leased(id, lease.lease_id, {"eta.WG1"}, "").status,
            LeaseStatus::kCancelled);
  EXPECT_EQ(store.fail_leased(id, lease.lease_id, "x", false, 3).status, LeaseStatus::kCancelled);
  const auto run = store.get_run(id);
  EXPECT_EQ(run->state, RunState::kCancelled);
  EXPECT_EQ(run->progress, 0.0);
  EXPECT_TRUE(store.list_channels({ChannelOwnerKind::kRun, id}).empty());
  sqlite::Connection raw(store.database_path());
  EXPECT_EQ(raw.query_int("SELECT COUNT(*) FROM staged_channels"), 0);
}

TEST_F(LeaseStoreTest, ExpiryRequeuesUntilMaxAttemptsThenFailsNamingThem) {
  Store store(temp_path());
  const auto id = queue_runs(store, 1)[0];
  for (int attempt = 1; attempt <= 3; ++attempt) {
    const auto lease = store.lease_run(std::nullopt, "node7 pid " + std::to_string(attempt), 1s);
    ASSERT_EQ(lease.status, LeaseOffer::Status::kLeased) << attempt;
    EXPECT_EQ(lease.grant.run.attempts, attempt);
    ASSERT_EQ(
        store.stage_channels(id, lease.grant.lease_id, {ramp("eta.WG1", 5)}, kUnlimited).status,
        LeaseStatus::kHeld);
    // Not yet expired: nothing happens.
    EXPECT_TRUE(store.expire_leases(lease.grant.expires_at - 1, 3).empty());
    const auto expired = store.expire_leases(lease.grant.expires_at, 3);
    ASSERT_EQ(expired.size(), 1u);
    EXPECT_EQ(expired[0].attempts, attempt);
    EXPECT_EQ(expired[0].requeued, attempt < 3);
    EXPECT_EQ(expired[0].worker, "node7 pid " + std::to_string(attempt));
  }
  const auto run = store.get_run(id);
  EXPECT_EQ(run->state, RunState::kFailed);
  EXPECT_EQ(run->attempts, 3);
  EXPECT_NE(run->error.find("started 3 times"), std::string::npos) << run->error;
  EXPECT_NE(run->error.find("max_attempts 3"), std::string::npos) << run->error;
  EXPECT_NE(run->error.find("node7 pid 3"), std::string::npos) << run->error;
  EXPECT_EQ(store.get_batch(run->batch_id)->state, RunState::kFailed);
  EXPECT_EQ(store.lease_run(std::nullopt, "w", 1s).status, LeaseOffer::Status::kNothingQueued);
  sqlite::Connection raw(store.database_path());
  EXPECT_EQ(raw.query_int("SELECT COUNT(*) FROM staged_channels"), 0);
}

TEST_F(LeaseStoreTest, FailAndGiveBack) {
  Store store(temp_path());
  const auto ids = queue_runs(store, 2);
  const auto a = store.lease_run(ids[0], "w", 30s).grant;
  ASSERT_EQ(store.fail_leased(ids[0], a.lease_id, "engine diverged at t = 3 s", false, 3).status,
            LeaseStatus::kHeld);
  EXPECT_EQ(store.get_run(ids[0])->state, RunState::kFailed);
  EXPECT_EQ(store.get_run(ids[0])->error, "engine diverged at t = 3 s");

  const auto b = store.lease_run(ids[1], "w", 30s).grant;
  ASSERT_EQ(store.fail_leased(ids[1], b.lease_id, "", true, 3).status, LeaseStatus::kHeld);
  const auto given_back = store.get_run(ids[1]);
  EXPECT_EQ(given_back->state, RunState::kQueued);
  EXPECT_TRUE(given_back->lease_id.empty());
  EXPECT_EQ(store.renew_lease(ids[1], b.lease_id).status, LeaseStatus::kLost);
  const auto c = store.lease_run(std::nullopt, "w", 30s).grant;
  EXPECT_EQ(c.run.attempts, 2);
  // Given back at its last allowed attempt, the run fails naming the attempts.
  ASSERT_EQ(store.fail_leased(ids[1], c.lease_id, "SIGTERM", true, 2).status, LeaseStatus::kHeld);
  const auto failed = store.get_run(ids[1]);
  EXPECT_EQ(failed->state, RunState::kFailed);
  EXPECT_NE(failed->error.find("started 2 times"), std::string::npos) << failed->error;
  EXPECT_NE(failed->error.find("SIGTERM"), std::string::npos) << failed->error;
}

TEST_F(LeaseStoreTest, StartUpKeepsRemoteLeasesAndRequeuesOnlyLocalRuns) {
  std::vector<std::int64_t> ids;
  std::string lease_id;
  {
    Store store(temp_path());
    ids = queue_runs(store, 2);
    ASSERT_TRUE(store.mark_running(ids[0]));  // the local executor's
    const auto lease = store.lease_run(ids[1], "w", 5s).grant;
    lease_id = lease.lease_id;
    ASSERT_EQ(store.stage_channels(ids[1], lease_id, {ramp("eta.WG1", 5)}, kUnlimited).status,
              LeaseStatus::kHeld);
    // Its expiry passes while the server is down.
    sqlite::Connection raw(store.database_path());
    raw.exec("UPDATE runs SET lease_expires_at = 1000 WHERE id = " + std::to_string(ids[1]));
  }
  Store store(temp_path());
  EXPECT_EQ(store.renew_all_leases(), 1);
  EXPECT_EQ(store.requeue_interrupted(), std::vector<std::int64_t>{ids[0]});
  EXPECT_EQ(store.get_run(ids[0])->state, RunState::kQueued);
  const auto leased = store.get_run(ids[1]);
  EXPECT_EQ(leased->state, RunState::kRunning);
  EXPECT_NEAR(static_cast<double>(*leased->lease_expires_at - now_ms()), 5000.0, 1000.0);
  EXPECT_TRUE(store.expire_leases(now_ms(), 3).empty());
  // The worker carries on: its staged channel is still there and it completes.
  EXPECT_EQ(store.complete_leased(ids[1], lease_id, {"eta.WG1"}, "").status, LeaseStatus::kHeld);
  EXPECT_EQ(store.list_channels({ChannelOwnerKind::kRun, ids[1]}).size(), 1u);
}

TEST_F(LeaseStoreTest, ExecutorJobIsRecordedAndListedWhileActive) {
  Store store(temp_path());
  const auto ids = queue_runs(store, 3);
  EXPECT_TRUE(store.set_executor_job(ids[0], "4711"));
  EXPECT_TRUE(store.set_executor_job(ids[2], "4713"));
  EXPECT_FALSE(store.set_executor_job(9999, "1"));
  EXPECT_EQ(store.get_run(ids[0])->executor_job, "4711");
  EXPECT_EQ(store.get_run(ids[1])->executor_job, "");
  ASSERT_TRUE(store.cancel_run(ids[2]));
  const auto active = store.runs_with_executor_job();
  ASSERT_EQ(active.size(), 1u);
  EXPECT_EQ(active[0].id, ids[0]);
  EXPECT_EQ(active[0].executor_job, "4711");
}

TEST_F(LeaseStoreTest, ABackendFailsQueuedAndLeasedRunsAndTheWorkerIsRefused) {
  Store store(temp_path());
  const auto ids = queue_runs(store, 3);
  EXPECT_TRUE(store.fail_active(ids[0], "Slurm job 12 ended FAILED (NonZeroExitCode)"));
  const auto lease = store.lease_run(ids[1], "w", 30s).grant;
  ASSERT_EQ(store.stage_channels(ids[1], lease.lease_id, {ramp("eta.WG1", 5)}, kUnlimited).status,
            LeaseStatus::kHeld);
  EXPECT_TRUE(store.fail_active(ids[1], "Slurm job 13 ended NODE_FAIL"));
  EXPECT_FALSE(store.fail_active(ids[1], "again"));
  EXPECT_EQ(store.get_run(ids[0])->state, RunState::kFailed);
  EXPECT_EQ(store.get_run(ids[0])->error, "Slurm job 12 ended FAILED (NonZeroExitCode)");
  EXPECT_EQ(store.get_run(ids[1])->error, "Slurm job 13 ended NODE_FAIL");
  EXPECT_EQ(store.complete_leased(ids[1], lease.lease_id, {"eta.WG1"}, "").status,
            LeaseStatus::kLost);
  EXPECT_TRUE(store.list_channels({ChannelOwnerKind::kRun, ids[1]}).empty());
  EXPECT_EQ(store.get_run(ids[2])->state, RunState::kQueued);
}

TEST_F(LeaseStoreTest, AVersionOneDatabaseMigratesInPlace) {
  const auto path = temp_path() / kDatabaseFileName;
  {
    // A database as a version-1 build left it: its schema, a finished run with a channel
    // and a run it was running when it stopped.
    sqlite::Connection raw(path);
    raw.exec("PRAGMA journal_mode=WAL");
    raw.exec(schema_migrations()[0]);
    raw.exec("PRAGMA user_version=1");
    raw.exec(
        "INSERT INTO batches (kind, label, phases_json, group_count, request_json, state, "
        "created_at) VALUES ('single', 'old', '[0.0]', 2, '{}', 'RUNNING', 1)");
    raw.exec(
        "INSERT INTO runs (batch_id, group_index, case_name, phase_deg, source, spec_json, "
        "spec_hash, engine_version, state, progress, created_at, started_at, finished_at) "
        "VALUES (1, 0, 'F11', 0, 'SIMULATED', '{}', 'h', 'e1', 'SUCCEEDED', 1, 1, 1, 2), "
        "(1, 1, 'F14', 0, 'SIMULATED', '{}', 'h2', 'e1', 'RUNNING', 0.5, 1, 1, NULL)");
    raw.exec(
        "INSERT INTO channels (owner_kind, owner_id, name, start_time, dt, sample_count, "
        "chunk_samples, chunk_count, checksum) VALUES ('run', 1, 'eta.WG1', 0, 0.005, 0, "
        "65536, 0, 'cbf29ce484222325')");
  }
  Store store(temp_path());
  EXPECT_EQ(store.schema_version(), Store::latest_schema_version());
  EXPECT_EQ(store.integrity_check(), "ok");
  const auto done = store.get_run(1);
  ASSERT_TRUE(done.has_value());
  EXPECT_EQ(done->state, RunState::kSucceeded);
  EXPECT_EQ(done->attempts, 0);
  EXPECT_EQ(done->lease_id, "");
  EXPECT_EQ(done->lease_worker, "");
  EXPECT_FALSE(done->lease_expires_at.has_value());
  EXPECT_EQ(done->executor_job, "");
  EXPECT_EQ(store.list_channels({ChannelOwnerKind::kRun, 1}).size(), 1u);
  // The old build's RUNNING run was a local one: requeued as before, then leasable.
  EXPECT_EQ(store.renew_all_leases(), 0);
  EXPECT_EQ(store.requeue_interrupted(), std::vector<std::int64_t>{2});
  const auto lease = store.lease_run(std::nullopt, "w", 30s);
  ASSERT_EQ(lease.status, LeaseOffer::Status::kLeased);
  EXPECT_EQ(lease.grant.run.id, 2);
  EXPECT_EQ(lease.grant.run.attempts, 1);
  EXPECT_TRUE(store.set_executor_job(2, "99"));
}

}  // namespace
}  // namespace basintwin::server
