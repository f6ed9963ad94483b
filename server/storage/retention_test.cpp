// Retention in the store: deleting whole batches (runs, channels, decompositions) in one
// transaction, the batches kept and why (active members, a pending decomposition, a result
// reused by a kept batch), dry runs, the space given back, and a process killed inside the
// deletion's transaction leaving the file as it was (SQLite's atomic commit: the rows are
// either all there or all gone, and PRAGMA integrity_check is ok).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>

#include "server/storage/sqlite.hpp"
#include "server/storage/store.hpp"
#include "tests/testing/temp_dir.hpp"

namespace basintwin::server {
namespace {

using basintwin::testing::TempDirTest;

NewRun simulated_run(double phase, const std::string& spec = "{\"a\":1}") {
  NewRun run;
  run.case_name = "F11";
  run.phase_deg = phase;
  run.spec_json = spec;
  run.spec_hash = "hash-of-" + spec;
  run.engine_version = "engine-1";
  return run;
}

Channel ramp(const std::string& name, std::size_t samples, double scale) {
  Channel channel{name, 0.0, 0.01, {}};
  for (std::size_t i = 0; i < samples; ++i)
    channel.values.push_back(scale * static_cast<double>(i));
  return channel;
}

// Rows of a table, counted through a connection of the test's own.
std::int64_t rows(const std::filesystem::path& dir, const std::string& table) {
  sqlite::Connection db(dir / kDatabaseFileName, sqlite::Connection::Access::kReadOnly);
  return db.query_int("SELECT COUNT(*) FROM " + table);
}

class RetentionTest : public TempDirTest {
 protected:
  static constexpr std::size_t kSamples = 100000;  // 800 kB per channel

  // A pair whose twins SUCCEEDED with two channels each and whose decomposition stored two
  // parts: 6 channels of kSamples float64 samples.
  std::int64_t finished_pair(Store& store, const std::string& spec) {
    const auto batch = store.create_batch({.kind = BatchKind::kPair, .phases_deg = {0, 180}},
                                          {simulated_run(0, spec), simulated_run(180, spec)});
    for (const auto id : batch->run_ids) {
      EXPECT_TRUE(store.mark_running(id));
      EXPECT_TRUE(store.complete_run(
          id, {ramp("eta.WG1", kSamples, 1.0), ramp("surge", kSamples, 2.0)}, "engine-1"));
    }
    EXPECT_TRUE(store.claim_decomposition(batch->id, 0, batch->run_ids, {0, 180}));
    store.complete_decomposition(
        batch->id, 0, {ramp("surge.odd", kSamples, 3.0), ramp("surge.even", kSamples, 4.0)}, "{}",
        "analyzer-1");
    return batch->id;
  }
};

TEST_F(RetentionTest, DeletingABatchRemovesEveryRowOfItAndTheFileShrinks) {
  Store store(temp_path());
  EXPECT_EQ(store.auto_vacuum_mode(), 2) << "a new file has incremental vacuum";
  const auto gone = finished_pair(store, "{\"a\":1}");
  const auto kept = finished_pair(store, "{\"a\":2}");
  const auto gone_runs = store.get_batch(gone)->run_ids;

  const auto report = store.delete_batches({gone}, false);
  EXPECT_FALSE(report.dry_run);
  EXPECT_EQ(report.batch_ids, std::vector<std::int64_t>{gone});
  EXPECT_EQ(report.run_ids, gone_runs);
  EXPECT_EQ(report.decompositions, 1);
  // 6 channels of kSamples float64: exactly their bytes.
  EXPECT_EQ(report.sample_bytes, static_cast<std::int64_t>(6 * kSamples * 8));
  EXPECT_TRUE(report.kept.empty());
  // The file gives back at least 90 % of the deleted samples (the rest: b-tree pages).
  EXPECT_LT(report.file_bytes_after, report.file_bytes_before - report.sample_bytes * 9 / 10)
      << report.file_bytes_before << " -> " << report.file_bytes_after;
  EXPECT_EQ(report.file_bytes_after, store.file_bytes());

  EXPECT_FALSE(store.get_batch(gone).has_value());
  for (const auto id : gone_runs) EXPECT_FALSE(store.get_run(id).has_value());
  EXPECT_FALSE(store.get_decomposition(gone, 0).has_value());
  // Only the kept pair's rows are left: 4 run channels and 2 parts.
  EXPECT_EQ(rows(temp_path(), "runs"), 2);
  EXPECT_EQ(rows(temp_path(), "channels"), 6);
  EXPECT_EQ(rows(temp_path(), "channel_chunks"), 12);  // 2 chunks of 65536 samples a channel
  EXPECT_EQ(rows(temp_path(), "decompositions"), 1);
  EXPECT_EQ(rows(temp_path(), "summaries"), 1);
  EXPECT_EQ(rows(temp_path(), "batches"), 1);
  const auto kept_run = store.get_batch(kept)->run_ids[0];
  const auto channel = store.read_channel({ChannelOwnerKind::kRun, kept_run}, "surge");
  ASSERT_TRUE(channel.has_value());
  EXPECT_EQ(channel->values, ramp("surge", kSamples, 2.0).values);
  EXPECT_EQ(store.integrity_check(), "ok");
}

TEST_F(RetentionTest, ADryRunReportsTheSameAndWritesNothing) {
  Store store(temp_path());
  const auto batch = finished_pair(store, "{\"a\":1}");
  const auto size = store.file_bytes();
  const auto dry = store.delete_batches({batch}, true);
  EXPECT_TRUE(dry.dry_run);
  EXPECT_EQ(dry.batch_ids, std::vector<std::int64_t>{batch});
  EXPECT_EQ(dry.sample_bytes, static_cast<std::int64_t>(6 * kSamples * 8));
  EXPECT_TRUE(store.get_batch(batch).has_value());
  EXPECT_EQ(rows(temp_path(), "channel_chunks"), 12);  // 2 chunks of 65536 samples a channel
  EXPECT_EQ(store.file_bytes(), size);
  const auto real = store.delete_batches({batch}, false);
  EXPECT_EQ(real.sample_bytes, dry.sample_bytes);
  EXPECT_EQ(real.run_ids, dry.run_ids);
}

TEST_F(RetentionTest, ActiveReusedAndUnknownBatchesAreKeptWithTheirReason) {
  Store store(temp_path());
  const auto original = finished_pair(store, "{\"a\":1}");
  const auto original_run = store.get_batch(original)->run_ids[0];
  // A later single run answered from the original's crest twin.
  NewRun reuse = simulated_run(0);
  reuse.reused_from = original_run;
  const auto reuser = store.create_batch({.phases_deg = {0}}, {reuse})->id;
  const auto reuser_run = store.get_batch(reuser)->run_ids[0];
  const auto queued = store.create_batch({.phases_deg = {0}}, {simulated_run(0, "{\"q\":1}")})->id;

  auto report = store.delete_batches({original, queued, 999}, false);
  EXPECT_TRUE(report.batch_ids.empty());
  ASSERT_EQ(report.kept.size(), 3u);
  EXPECT_EQ(report.kept[0].batch_id, original);
  EXPECT_NE(report.kept[0].reason.find(
                "run " + std::to_string(reuser_run) + " of batch " + std::to_string(reuser) +
                " (kept) reuses the result of its run " + std::to_string(original_run)),
            std::string::npos)
      << report.kept[0].reason;
  EXPECT_EQ(report.kept[1].batch_id, queued);
  EXPECT_NE(report.kept[1].reason.find("is QUEUED (cancel it first)"), std::string::npos);
  EXPECT_EQ(report.kept[2].reason, "no batch with that id");
  EXPECT_TRUE(store.get_batch(original).has_value());

  // A decomposition being computed holds its batch.
  const auto pending =
      store.create_batch({.kind = BatchKind::kPair, .phases_deg = {0, 180}},
                         {simulated_run(0, "{\"p\":1}"), simulated_run(180, "{\"p\":1}")});
  for (const auto id : pending->run_ids) {
    store.mark_running(id);
    store.complete_run(id, {ramp("surge", 10, 1.0)}, "engine-1");
  }
  ASSERT_TRUE(store.claim_decomposition(pending->id, 0, pending->run_ids, {0, 180}));
  report = store.delete_batches({pending->id}, false);
  ASSERT_EQ(report.kept.size(), 1u);
  EXPECT_NE(report.kept[0].reason.find("decomposition of group 0 is being computed"),
            std::string::npos);

  // The reusing batch and the one it reuses go together; the reused channels go with it.
  report = store.delete_batches({reuser, original}, false);
  EXPECT_TRUE(report.kept.empty());
  EXPECT_EQ(report.batch_ids, (std::vector<std::int64_t>{original, reuser}));
  EXPECT_EQ(report.sample_bytes, static_cast<std::int64_t>(6 * kSamples * 8));
  EXPECT_FALSE(store.get_run(reuser_run).has_value());
  EXPECT_EQ(store.integrity_check(), "ok");
}

TEST_F(RetentionTest, PruneSelectsFinishedBatchesByAgeStateAndId) {
  Store store(temp_path());
  const auto a = finished_pair(store, "{\"a\":1}");
  const auto b = finished_pair(store, "{\"a\":2}");
  const auto queued = store.create_batch({.phases_deg = {0}}, {simulated_run(0, "{\"q\":1}")})->id;
  const auto cancelled =
      store.create_batch({.phases_deg = {0}}, {simulated_run(0, "{\"c\":1}")})->id;
  store.cancel_run(store.get_batch(cancelled)->run_ids[0]);
  EXPECT_EQ(store.prunable_batches({}), (std::vector<std::int64_t>{a, b, cancelled}))
      << "active batches are never prunable";
  EXPECT_EQ(store.prunable_batches({.states = {RunState::kCancelled}}),
            std::vector<std::int64_t>{cancelled});
  EXPECT_EQ(store.prunable_batches({.batch_ids = {b, queued}}), std::vector<std::int64_t>{b});
  EXPECT_TRUE(store.prunable_batches({.created_before = 1}).empty());
  EXPECT_EQ(store.prunable_batches({.created_before = now_ms() + 1000}).size(), 3u);
}

// kill -9 between the last DELETE and the COMMIT: the child process dies inside the
// transaction; the parent reopens the file and finds every row and sample still there.
TEST_F(RetentionTest, AProcessKilledInsideTheDeletionLeavesTheFileAsItWas) {
  std::int64_t batch = 0;
  std::vector<std::int64_t> run_ids;
  {
    Store store(temp_path());
    batch = finished_pair(store, "{\"a\":1}");
    run_ids = store.get_batch(batch)->run_ids;
  }
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    StoreOptions options;
    options.on_batches_deleted = [] { std::raise(SIGKILL); };
    Store store(temp_path(), options);
    store.delete_batches({batch}, false);
    std::_Exit(3);  // not reached: the hook killed the process before the commit
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the child was not killed inside the deletion";
  EXPECT_EQ(WTERMSIG(status), SIGKILL);

  Store store(temp_path());
  EXPECT_EQ(store.integrity_check(), "ok");
  ASSERT_TRUE(store.get_batch(batch).has_value());
  EXPECT_EQ(store.get_batch(batch)->run_ids, run_ids);
  EXPECT_EQ(store.get_batch(batch)->state, RunState::kSucceeded);
  const auto channel = store.read_channel({ChannelOwnerKind::kRun, run_ids[1]}, "eta.WG1");
  ASSERT_TRUE(channel.has_value());  // checksum verified on read
  EXPECT_EQ(channel->values, ramp("eta.WG1", kSamples, 1.0).values);
  EXPECT_TRUE(store.get_decomposition(batch, 0).has_value());
  EXPECT_EQ(rows(temp_path(), "channel_chunks"), 12);  // 2 chunks of 65536 samples a channel
  // And the deletion, done again, completes.
  EXPECT_EQ(store.delete_batches({batch}, false).batch_ids, std::vector<std::int64_t>{batch});
  EXPECT_EQ(rows(temp_path(), "channel_chunks"), 0);
}

}  // namespace
}  // namespace basintwin::server
