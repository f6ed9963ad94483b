// The SQLite store on a real database file in a temporary directory: durability across
// reopen, exact chunked channel round trips, idempotent migrations, integrity, queue
// transitions, batch states and result-reuse lookup.
#include "server/storage/store.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>

#include <xxhash.h>

#include "server/storage/schema.hpp"
#include "server/storage/sqlite.hpp"
#include "tests/testing/temp_dir.hpp"

namespace basintwin::server {
namespace {

using basintwin::testing::TempDirTest;

NewRun simulated_run(const std::string& case_name, double phase, int group = 0,
                     const std::string& spec = "{\"a\":1}") {
  NewRun run;
  run.group_index = group;
  run.case_name = case_name;
  run.phase_deg = phase;
  run.spec_json = spec;
  run.spec_hash = "hash-of-" + spec;
  run.engine_version = "engine-1";
  return run;
}

NewBatch batch_of(BatchKind kind, std::vector<double> phases, int groups = 1) {
  NewBatch batch;
  batch.kind = kind;
  batch.phases_deg = std::move(phases);
  batch.group_count = groups;
  return batch;
}

// A channel whose samples exercise every float64 class: normal, subnormal, signed zero,
// infinities and extremes. Round trips must be bit-exact.
Channel awkward_channel(const std::string& name, std::size_t count) {
  Channel channel{name, -1.25, 0.005, {}};
  for (std::size_t i = 0; i < count; ++i) {
    channel.values.push_back(std::sin(0.01 * static_cast<double>(i)) * 1e-3 +
                             static_cast<double>(i) * 1e-9);
  }
  if (count > 5) {
    channel.values[0] = -0.0;
    channel.values[1] = std::numeric_limits<double>::denorm_min();
    channel.values[2] = std::numeric_limits<double>::max();
    channel.values[3] = -std::numeric_limits<double>::infinity();
    channel.values[4] = std::numeric_limits<double>::lowest();
  }
  return channel;
}

void expect_bit_exact(const std::vector<double>& actual, const std::vector<double>& expected) {
  ASSERT_EQ(actual.size(), expected.size());
  for (std::size_t i = 0; i < actual.size(); ++i) {
    ASSERT_EQ(std::bit_cast<std::uint64_t>(actual[i]), std::bit_cast<std::uint64_t>(expected[i]))
        << "sample " << i;
  }
}

class StoreTest : public TempDirTest {};

TEST_F(StoreTest, SubmittedBatchSurvivesReopen) {
  std::int64_t batch_id = 0;
  {
    Store store(temp_path());
    const auto batch = store.create_batch(batch_of(BatchKind::kPair, {0, 180}),
                                          {simulated_run("F11", 0), simulated_run("F11", 180)});
    ASSERT_TRUE(batch.has_value());
    batch_id = batch->id;
    EXPECT_EQ(batch->state, RunState::kQueued);
    ASSERT_EQ(batch->run_ids.size(), 2u);
  }
  Store reopened(temp_path());
  const auto batch = reopened.get_batch(batch_id);
  ASSERT_TRUE(batch.has_value());
  EXPECT_EQ(batch->kind, BatchKind::kPair);
  EXPECT_EQ(batch->phases_deg, (std::vector<double>{0, 180}));
  ASSERT_EQ(batch->run_ids.size(), 2u);
  const auto run = reopened.get_run(batch->run_ids[1]);
  ASSERT_TRUE(run.has_value());
  EXPECT_EQ(run->case_name, "F11");
  EXPECT_EQ(run->phase_deg, 180.0);
  EXPECT_EQ(run->state, RunState::kQueued);
  EXPECT_EQ(run->spec_json, "{\"a\":1}");
  EXPECT_EQ(reopened.queued_run_ids(), batch->run_ids);
}

TEST_F(StoreTest, DatabaseIsInWalModeWithFullSync) {
  Store store(temp_path());
  sqlite::Connection raw(store.database_path());
  EXPECT_EQ(raw.query_text("PRAGMA journal_mode"), "wal");
  // synchronous is per connection: read it through the store's own, the one that writes (a
  // fresh connection reports the library's default and says nothing about the store's).
  constexpr int kFull = 2;
  EXPECT_EQ(store.synchronous_level(), kFull);
}

TEST_F(StoreTest, MigrationsAreIdempotent) {
  std::string schema_before;
  {
    Store store(temp_path());
    EXPECT_EQ(store.schema_version(), Store::latest_schema_version());
    store.create_batch(batch_of(BatchKind::kSingle, {0}), {simulated_run("F14", 0)});
  }
  {
    sqlite::Connection raw(temp_path() / kDatabaseFileName);
    schema_before = raw.query_text("SELECT group_concat(sql, ';') FROM sqlite_schema");
  }
  for (int reopen = 0; reopen < 3; ++reopen) {
    Store store(temp_path());
    EXPECT_EQ(store.schema_version(), Store::latest_schema_version());
    EXPECT_EQ(store.list_runs({}, 0, 10).size(), 1u);
  }
  sqlite::Connection raw(temp_path() / kDatabaseFileName);
  EXPECT_EQ(raw.query_text("SELECT group_concat(sql, ';') FROM sqlite_schema"), schema_before);
}

TEST_F(StoreTest, RefusesADatabaseFromANewerSchema) {
  { Store store(temp_path()); }
  {
    sqlite::Connection raw(temp_path() / kDatabaseFileName);
    raw.exec("PRAGMA user_version=" + std::to_string(Store::latest_schema_version() + 1));
  }
  try {
    Store store(temp_path());
    FAIL() << "opened a database with a newer schema";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("schema version"), std::string::npos) << e.what();
  }
}

TEST_F(StoreTest, ChunkedChannelRoundTripIsBitExact) {
  constexpr std::int64_t kChunk = 1000;
  constexpr std::size_t kSamples = 2500;  // two full chunks and a partial one
  Store store(temp_path(), StoreOptions{kChunk});
  const auto batch =
      store.create_batch(batch_of(BatchKind::kSingle, {0}), {simulated_run("F11", 0)});
  const std::int64_t run_id = batch->run_ids.at(0);
  ASSERT_TRUE(store.mark_running(run_id));
  const Channel surge = awkward_channel("surge", kSamples);
  const Channel empty{"empty", 0.0, 0.005, {}};
  const Channel one{"one", 2.0, 0.01, {42.0}};
  ASSERT_TRUE(store.complete_run(run_id, {surge, empty, one}, ""));

  Store reopened(temp_path(), StoreOptions{kChunk});
  const ChannelOwner owner{ChannelOwnerKind::kRun, run_id};
  const auto back = reopened.read_channel(owner, "surge");
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->start_time, surge.start_time);
  EXPECT_EQ(back->dt, surge.dt);
  expect_bit_exact(back->values, surge.values);
  EXPECT_TRUE(reopened.read_channel(owner, "empty")->values.empty());
  expect_bit_exact(reopened.read_channel(owner, "one")->values, one.values);
  EXPECT_FALSE(reopened.read_channel(owner, "heave").has_value());

  const auto info = reopened.find_channel(owner, "surge");
  ASSERT_TRUE(info.has_value());
  EXPECT_EQ(info->sample_count, static_cast<std::int64_t>(kSamples));
  EXPECT_EQ(info->chunk_count, 3);

  // Stored as three BLOB rows, never a row per sample.
  sqlite::Connection raw(reopened.database_path());
  EXPECT_EQ(raw.query_int("SELECT COUNT(*) FROM channel_chunks WHERE channel_id = " +
                          std::to_string(info->id)),
            3);

  // Windows that start and end inside chunks and straddle boundaries; past the end clips.
  const std::vector<std::pair<std::int64_t, std::int64_t>> windows{
      {0, 10}, {995, 10}, {999, 1002}, {1000, 1000}, {2490, 100}, {3000, 5}, {0, 2500}};
  for (const auto& [first, count] : windows) {
    const auto samples = reopened.read_samples(info->id, first, count);
    const auto from = std::min<std::int64_t>(first, kSamples);
    const auto to = std::min<std::int64_t>(first + count, kSamples);
    expect_bit_exact(samples,
                     std::vector<double>(surge.values.begin() + from, surge.values.begin() + to));
  }
}

TEST_F(StoreTest, CorruptChannelDataIsDetectedOnRead) {
  Store store(temp_path(), StoreOptions{16});
  const auto batch =
      store.create_batch(batch_of(BatchKind::kSingle, {0}), {simulated_run("F11", 0)});
  const std::int64_t run_id = batch->run_ids.at(0);
  store.mark_running(run_id);
  store.complete_run(run_id, {awkward_channel("heave", 40)}, "");
  {
    sqlite::Connection raw(store.database_path());
    // Flip one sample's bits in the middle chunk (same length, so only the checksum notices).
    raw.exec("UPDATE channel_chunks SET data = zeroblob(length(data)) WHERE chunk_index = 1");
  }
  try {
    store.read_channel({ChannelOwnerKind::kRun, run_id}, "heave");
    FAIL() << "corrupt channel read without error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'heave'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("corrupt"), std::string::npos) << e.what();
  }
}

TEST_F(StoreTest, IntegrityCheckIsOkAfterWork) {
  Store store(temp_path(), StoreOptions{64});
  for (int i = 0; i < 5; ++i) {
    const auto batch = store.create_batch(batch_of(BatchKind::kPair, {0, 180}),
                                          {simulated_run("F11", 0), simulated_run("F11", 180)});
    for (const auto id : batch->run_ids) {
      store.mark_running(id);
      store.update_progress(id, 0.5);
      store.complete_run(id, {awkward_channel("eta.WG1", 300)}, "");
    }
  }
  EXPECT_EQ(store.integrity_check(), "ok");
  sqlite::Connection raw(store.database_path());
  sqlite::Statement violations(raw, "PRAGMA foreign_key_check");
  EXPECT_FALSE(violations.step()) << "a foreign key points nowhere";
}

TEST_F(StoreTest, QueueTransitionsOnlyFromTheirSourceState) {
  Store store(temp_path());
  const auto batch =
      store.create_batch(batch_of(BatchKind::kSingle, {0}), {simulated_run("F11", 0)});
  const std::int64_t id = batch->run_ids.at(0);
  EXPECT_FALSE(store.update_progress(id, 0.5)) << "progress on a QUEUED run";
  EXPECT_FALSE(store.complete_run(id, {}, "")) << "completed a QUEUED run";
  ASSERT_TRUE(store.mark_running(id));
  EXPECT_FALSE(store.mark_running(id)) << "started twice";
  EXPECT_TRUE(store.update_progress(id, 1.7));
  EXPECT_EQ(store.get_run(id)->progress, 1.0) << "progress clamps to [0, 1]";
  EXPECT_EQ(store.get_batch(batch->id)->state, RunState::kRunning);
  ASSERT_TRUE(store.fail_run(id, "engine exploded at t = 3 s"));
  const auto run = store.get_run(id);
  EXPECT_EQ(run->state, RunState::kFailed);
  EXPECT_EQ(run->error, "engine exploded at t = 3 s");
  ASSERT_TRUE(run->finished_at.has_value());
  EXPECT_FALSE(store.cancel_run(id)) << "cancelled a terminal run";
  EXPECT_EQ(store.get_batch(batch->id)->state, RunState::kFailed);
}

// Every field of two records of one run.
void expect_same_run(const RunRecord& a, const RunRecord& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.batch_id, b.batch_id);
  EXPECT_EQ(a.group_index, b.group_index);
  EXPECT_EQ(a.case_name, b.case_name);
  EXPECT_EQ(a.phase_deg, b.phase_deg);
  EXPECT_EQ(a.source, b.source);
  EXPECT_EQ(a.spec_json, b.spec_json);
  EXPECT_EQ(a.spec_hash, b.spec_hash);
  EXPECT_EQ(a.engine_version, b.engine_version);
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.progress, b.progress);
  EXPECT_EQ(a.error, b.error);
  EXPECT_EQ(a.created_at, b.created_at);
  EXPECT_EQ(a.started_at, b.started_at);
  EXPECT_EQ(a.finished_at, b.finished_at);
  EXPECT_EQ(a.reused_from, b.reused_from);
  EXPECT_EQ(a.attempts, b.attempts);
  EXPECT_EQ(a.lease_id, b.lease_id);
  EXPECT_EQ(a.lease_worker, b.lease_worker);
  EXPECT_EQ(a.lease_expires_at, b.lease_expires_at);
  EXPECT_EQ(a.executor_job, b.executor_job);
  EXPECT_EQ(a.version, b.version);
}

// A write returns the run exactly as a read afterwards sees it (UPDATE ... RETURNING), and
// every write adds one to the run's version, so records of one run can be ordered; a
// transition that does not apply returns nothing and leaves the version alone.
TEST_F(StoreTest, EveryWriteReturnsTheRunAsStoredAndAdvancesItsVersion) {
  Store store(temp_path());
  const auto batch = store.create_batch(batch_of(BatchKind::kSingle, {0, 180}),
                                        {simulated_run("F11", 0), simulated_run("F11", 180)});
  const std::int64_t id = batch->run_ids.at(0);
  EXPECT_EQ(store.get_run(id)->version, 1) << "a new run";
  std::int64_t version = 1;
  const auto check = [&](const std::optional<RunRecord>& written, RunState state,
                         const char* what) {
    SCOPED_TRACE(what);
    ASSERT_TRUE(written.has_value());
    EXPECT_EQ(written->state, state);
    EXPECT_EQ(written->version, ++version);
    expect_same_run(*written, *store.get_run(id));
  };
  check(store.mark_running(id), RunState::kRunning, "mark_running");
  check(store.update_progress(id, 0.25), RunState::kRunning, "update_progress");
  EXPECT_EQ(store.get_run(id)->progress, 0.25);
  check(store.set_executor_job(id, "4711"), RunState::kRunning, "set_executor_job");
  check(store.requeue_run(id), RunState::kQueued, "requeue_run");
  EXPECT_FALSE(store.update_progress(id, 0.5)) << "progress on a QUEUED run";
  EXPECT_EQ(store.get_run(id)->version, version) << "a write that did not apply";
  check(store.mark_running(id), RunState::kRunning, "mark_running again");
  check(store.complete_run(id, {awkward_channel("surge", 10)}, "engine-2"), RunState::kSucceeded,
        "complete_run");
  EXPECT_EQ(store.get_run(id)->engine_version, "engine-2");
  EXPECT_FALSE(store.cancel_run(id)) << "cancelled a terminal run";
  EXPECT_EQ(store.get_run(id)->version, version);

  const std::int64_t other = batch->run_ids.at(1);
  const auto cancelled = store.cancel_run(other);
  ASSERT_TRUE(cancelled.has_value());
  EXPECT_EQ(cancelled->version, 2);
  expect_same_run(*cancelled, *store.get_run(other));
  EXPECT_EQ(store.get_batch(batch->id)->state, RunState::kCancelled)
      << "the batch is refreshed by the write that returns the record";
}

TEST_F(StoreTest, FailActiveReturnsTheFailedRun) {
  Store store(temp_path());
  const auto batch =
      store.create_batch(batch_of(BatchKind::kSingle, {0}), {simulated_run("F11", 0)});
  const std::int64_t id = batch->run_ids.at(0);
  const auto failed = store.fail_active(id, "the Slurm job ended TIMEOUT");
  ASSERT_TRUE(failed.has_value());
  EXPECT_EQ(failed->state, RunState::kFailed);
  EXPECT_EQ(failed->error, "the Slurm job ended TIMEOUT");
  EXPECT_EQ(failed->version, 2);
  expect_same_run(*failed, *store.get_run(id));
  EXPECT_FALSE(store.fail_active(id, "again")) << "a run that had ended";
}

TEST_F(StoreTest, RunningRunsAreRequeuedAfterACrash) {
  {
    Store store(temp_path());
    const auto batch = store.create_batch(batch_of(BatchKind::kPair, {0, 180}),
                                          {simulated_run("F11", 0), simulated_run("F11", 180)});
    store.mark_running(batch->run_ids[0]);
    store.update_progress(batch->run_ids[0], 0.4);
    // The process "dies" here: the store goes away with a RUNNING run.
  }
  Store store(temp_path());
  EXPECT_EQ(store.requeue_interrupted(), std::vector<std::int64_t>{1});
  const auto runs = store.list_runs({}, 0, 10);
  ASSERT_EQ(runs.size(), 2u);
  for (const auto& run : runs) {
    EXPECT_EQ(run.state, RunState::kQueued);
    EXPECT_EQ(run.progress, 0.0);
  }
  EXPECT_EQ(store.queued_run_ids().size(), 2u);
  EXPECT_EQ(store.get_batch(runs[0].batch_id)->state, RunState::kQueued);
}

TEST_F(StoreTest, CreateBatchRefusesPastTheQueueLimitAndWritesNothing) {
  Store store(temp_path());
  ASSERT_TRUE(store.create_batch(batch_of(BatchKind::kPair, {0, 180}),
                                 {simulated_run("F11", 0), simulated_run("F11", 180)}, 3));
  EXPECT_FALSE(store.create_batch(batch_of(BatchKind::kPair, {0, 180}),
                                  {simulated_run("F14", 0), simulated_run("F14", 180)}, 3));
  EXPECT_EQ(store.list_runs({}, 0, 10).size(), 2u);
  EXPECT_EQ(store.list_batches({}, 0, 10).size(), 1u);
  ASSERT_TRUE(store.create_batch(batch_of(BatchKind::kSingle, {0}), {simulated_run("F14", 0)}, 3));
  EXPECT_EQ(store.count_queued(), 3);
}

TEST_F(StoreTest, ReuseLookupMatchesSpecAndEngineVersion) {
  Store store(temp_path());
  const auto first = store.create_batch(batch_of(BatchKind::kSingle, {0}),
                                        {simulated_run("F11", 0, 0, "{\"x\":1}")});
  const std::int64_t id = first->run_ids.at(0);
  EXPECT_FALSE(store.find_reusable_run("hash-of-{\"x\":1}", "engine-1", "{\"x\":1}"))
      << "a QUEUED run is not a result";
  store.mark_running(id);
  store.complete_run(id, {awkward_channel("surge", 10)}, "");
  EXPECT_EQ(store.find_reusable_run("hash-of-{\"x\":1}", "engine-1", "{\"x\":1}"), id);
  EXPECT_FALSE(store.find_reusable_run("hash-of-{\"x\":1}", "engine-2", "{\"x\":1}"));
  EXPECT_FALSE(store.find_reusable_run("hash-of-{\"x\":2}", "engine-1", "{\"x\":2}"));
  // Same hash but different text (a collision) must not be reused.
  EXPECT_FALSE(store.find_reusable_run("hash-of-{\"x\":1}", "engine-1", "{\"x\":3}"));

  NewRun reuse = simulated_run("F11", 0, 0, "{\"x\":1}");
  reuse.reused_from = id;
  const auto second = store.create_batch(batch_of(BatchKind::kSingle, {0}), {reuse}, 0);
  ASSERT_TRUE(second.has_value()) << "a reused run takes no queue slot";
  EXPECT_EQ(second->state, RunState::kSucceeded);
  const auto reused = store.get_run(second->run_ids.at(0));
  EXPECT_EQ(reused->state, RunState::kSucceeded);
  EXPECT_EQ(reused->reused_from, id);
  // Lookup keeps answering with the original, never the reuse.
  EXPECT_EQ(store.find_reusable_run("hash-of-{\"x\":1}", "engine-1", "{\"x\":1}"), id);
}

TEST_F(StoreTest, PairBatchSucceedsOnlyAfterItsDecomposition) {
  Store store(temp_path());
  const auto batch = store.create_batch(batch_of(BatchKind::kPair, {0, 180}),
                                        {simulated_run("F11", 0), simulated_run("F11", 180)});
  for (const auto id : batch->run_ids) {
    store.mark_running(id);
    store.complete_run(id, {awkward_channel("surge", 20)}, "");
  }
  EXPECT_EQ(store.get_batch(batch->id)->state, RunState::kRunning) << "decomposition pending";
  EXPECT_DOUBLE_EQ(store.get_batch(batch->id)->progress, 1.0);
  ASSERT_TRUE(store.claim_decomposition(batch->id, 0, batch->run_ids, {0, 180}));
  EXPECT_FALSE(store.claim_decomposition(batch->id, 0, batch->run_ids, {0, 180}))
      << "claimed twice";
  store.complete_decomposition(batch->id, 0, {awkward_channel("surge.odd", 20)}, "{\"peak\":1.5}",
                               "analysis-1");
  const auto done = store.get_batch(batch->id);
  EXPECT_EQ(done->state, RunState::kSucceeded);
  EXPECT_TRUE(done->finished_at.has_value());
  const auto decomposition = store.get_decomposition(batch->id, 0);
  ASSERT_TRUE(decomposition.has_value());
  EXPECT_EQ(decomposition->state, DecompositionState::kSucceeded);
  EXPECT_EQ(decomposition->summary_json, "{\"peak\":1.5}");
  EXPECT_EQ(decomposition->run_ids, batch->run_ids);
  const auto parts = store.list_channels({ChannelOwnerKind::kDecomposition, decomposition->id});
  ASSERT_EQ(parts.size(), 1u);
  EXPECT_EQ(parts[0].name, "surge.odd");
}

TEST_F(StoreTest, MeasuredUploadFillsEachPhaseSlotOnce) {
  Store store(temp_path());
  const auto batch = store.create_batch(batch_of(BatchKind::kPair, {0, 180}), {});
  EXPECT_EQ(batch->state, RunState::kQueued) << "waiting for uploads";
  NewRun measured = simulated_run("F11-basin", 0);
  measured.source = RunSource::kMeasured;
  const auto first = store.insert_measured_run(batch->id, measured, {awkward_channel("surge", 8)});
  ASSERT_TRUE(first.has_value());
  EXPECT_FALSE(store.insert_measured_run(batch->id, measured, {})) << "phase 0 twice";
  EXPECT_EQ(store.get_batch(batch->id)->state, RunState::kRunning) << "one member still missing";
  const auto run = store.get_run(*first);
  EXPECT_EQ(run->source, RunSource::kMeasured);
  EXPECT_EQ(run->state, RunState::kSucceeded);
}

TEST_F(StoreTest, ListRunsFiltersAndPages) {
  Store store(temp_path());
  const auto a = store.create_batch(batch_of(BatchKind::kPair, {0, 180}),
                                    {simulated_run("F11", 0), simulated_run("F11", 180)});
  const auto b = store.create_batch(batch_of(BatchKind::kPair, {0, 180}),
                                    {simulated_run("F14", 0), simulated_run("F14", 180)});
  store.mark_running(b->run_ids[0]);
  EXPECT_EQ(store.list_runs({.state = RunState::kRunning}, 0, 10).size(), 1u);
  EXPECT_EQ(store.list_runs({.batch_id = a->id}, 0, 10).size(), 2u);
  EXPECT_EQ(store.list_runs({.case_name = "F14"}, 0, 10).size(), 2u);
  const auto page1 = store.list_runs({}, 0, 3);
  ASSERT_EQ(page1.size(), 3u);
  const auto page2 = store.list_runs({}, page1.back().id, 3);
  ASSERT_EQ(page2.size(), 1u);
  EXPECT_GT(page2[0].id, page1.back().id);
  EXPECT_EQ(store.list_batches({.state = RunState::kRunning}, 0, 10).size(), 1u);
}

// The public checksum is FNV-1a 64. Published test vectors (the FNV reference's test
// suite, fnv_test.c: FNV-1a 64 of "", "a" and "foobar"), and channel_checksums (several
// inputs hashed in one loop) against a byte-at-a-time FNV-1a written here, for 0 to 9
// inputs of unequal lengths (the lanes' common part and each one's rest): exact.
TEST(ChannelChecksumTest, IsFnv1a64AndTheSameForInputsHashedTogether) {
  const auto fnv_of = [](std::string_view text) {
    ChannelChecksum checksum;
    checksum.update({reinterpret_cast<const std::uint8_t*>(text.data()), text.size()});
    return checksum.hex();
  };
  EXPECT_EQ(fnv_of(""), "cbf29ce484222325");
  EXPECT_EQ(fnv_of("a"), "af63dc4c8601ec8c");
  EXPECT_EQ(fnv_of("foobar"), "85944171f73967e8");

  const auto reference = [](std::span<const std::uint8_t> bytes) {
    std::uint64_t hash = 14695981039346656037ULL;                                   // offset basis
    for (const std::uint8_t byte : bytes) hash = (hash ^ byte) * 1099511628211ULL;  // FNV prime
    return hash;
  };
  std::vector<std::vector<std::uint8_t>> data;
  const std::size_t lengths[] = {96008, 0, 1, 96008, 7, 96000, 8, 96008, 12345};
  std::uint32_t seed = 12345;
  for (const std::size_t length : lengths) {
    std::vector<std::uint8_t> bytes(length);
    for (auto& byte : bytes) {
      seed = seed * 1664525u + 1013904223u;
      byte = static_cast<std::uint8_t>(seed >> 24);
    }
    data.push_back(std::move(bytes));
  }
  for (std::size_t count = 0; count <= data.size(); ++count) {
    std::vector<std::span<const std::uint8_t>> inputs(data.begin(), data.begin() + count);
    const std::vector<std::uint64_t> together = channel_checksums(inputs);
    ASSERT_EQ(together.size(), count);
    for (std::size_t i = 0; i < count; ++i) {
      EXPECT_EQ(together[i], reference(inputs[i])) << count << " inputs, input " << i;
      ChannelChecksum alone;
      alone.update(inputs[i]);
      EXPECT_EQ(checksum_hex(together[i]), alone.hex());
    }
  }
}

// Since schema version 3 a channel also stores the XXH3-64 of its bytes (data_hash), and
// reads verify that instead of the slower FNV-1a checksum, which stays the public one.
TEST_F(StoreTest, ReadsVerifyTheDataHashAndOlderChannelsTheirChecksum) {
  Store store(temp_path(), StoreOptions{16});
  const auto batch =
      store.create_batch(batch_of(BatchKind::kSingle, {0}), {simulated_run("F11", 0)});
  const std::int64_t run_id = batch->run_ids.at(0);
  store.mark_running(run_id);
  const Channel heave = awkward_channel("heave", 40);
  const Channel surge = awkward_channel("surge", 40);
  store.complete_run(run_id, {heave, surge}, "");
  const ChannelOwner owner{ChannelOwnerKind::kRun, run_id};
  sqlite::Connection raw(store.database_path());

  // The stored hash is the XXH3-64 (the library's one-shot function, seed 0) of the
  // little-endian samples, and the checksum is still FNV-1a 64 of the same bytes.
  const auto bytes = encode_float64_le(heave.values);
  char expected[17];
  std::snprintf(expected, sizeof expected, "%016llx",
                static_cast<unsigned long long>(XXH3_64bits(bytes.data(), bytes.size())));
  EXPECT_EQ(raw.query_text("SELECT data_hash FROM channels WHERE name = 'heave'"), expected);
  ChannelChecksum fnv;
  fnv.update(bytes);
  EXPECT_EQ(store.find_channel(owner, "heave")->checksum, fnv.hex());

  // Corrupt data whose FNV-1a checksum is made to match: the data hash still catches it.
  const auto heave_id = store.find_channel(owner, "heave")->id;
  raw.exec(
      "UPDATE channel_chunks SET data = zeroblob(length(data)) WHERE chunk_index = 1 AND "
      "channel_id = " +
      std::to_string(heave_id));
  std::vector<double> altered = heave.values;
  std::fill(altered.begin() + 16, altered.begin() + 32, 0.0);
  ChannelChecksum altered_fnv;
  altered_fnv.update(encode_float64_le(altered));
  raw.exec("UPDATE channels SET checksum = '" + altered_fnv.hex() +
           "' WHERE id = " + std::to_string(heave_id));
  try {
    store.read_channel(owner, "heave");
    FAIL() << "corrupt channel read without error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("data hash"), std::string::npos) << e.what();
  }

  // A channel without a data hash (stored before version 3) is verified with its checksum.
  raw.exec("UPDATE channels SET data_hash = NULL WHERE name = 'surge'");
  expect_bit_exact(store.read_channel(owner, "surge")->values, surge.values);
  const auto surge_id = store.find_channel(owner, "surge")->id;
  raw.exec(
      "UPDATE channel_chunks SET data = zeroblob(length(data)) WHERE chunk_index = 2 AND "
      "channel_id = " +
      std::to_string(surge_id));
  try {
    store.read_channel(owner, "surge");
    FAIL() << "corrupt channel read without error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'surge'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("with checksum"), std::string::npos) << e.what();
  }
}

TEST_F(StoreTest, AVersionTwoDatabaseKeepsItsChannelsReadable) {
  const Channel old = awkward_channel("eta.WG1", 300);
  {
    // A file as a version-2 build left it: a finished run and one channel in one chunk.
    sqlite::Connection raw(temp_path() / kDatabaseFileName);
    raw.exec("PRAGMA journal_mode=WAL");
    raw.exec(schema_migrations()[0]);
    raw.exec(schema_migrations()[1]);
    raw.exec("PRAGMA user_version=2");
    raw.exec(
        "INSERT INTO batches (kind, label, phases_json, group_count, request_json, state, "
        "created_at) VALUES ('single', 'old', '[0.0]', 1, '{}', 'SUCCEEDED', 1)");
    raw.exec(
        "INSERT INTO runs (batch_id, group_index, case_name, phase_deg, source, spec_json, "
        "spec_hash, engine_version, state, progress, created_at, started_at, finished_at) "
        "VALUES (1, 0, 'F11', 0, 'SIMULATED', '{}', 'h', 'e1', 'SUCCEEDED', 1, 1, 1, 2)");
    const auto bytes = encode_float64_le(old.values);
    ChannelChecksum checksum;
    checksum.update(bytes);
    raw.exec(
        "INSERT INTO channels (owner_kind, owner_id, name, start_time, dt, sample_count, "
        "chunk_samples, chunk_count, checksum) VALUES ('run', 1, 'eta.WG1', -1.25, 0.005, 300, "
        "65536, 1, '" +
        checksum.hex() + "')");
    sqlite::Statement chunk(raw,
                            "INSERT INTO channel_chunks (channel_id, chunk_index, data) VALUES "
                            "(1, 0, ?)");
    chunk.bind_blob(1, bytes).run();
  }
  Store store(temp_path());
  EXPECT_EQ(store.schema_version(), Store::latest_schema_version());
  EXPECT_EQ(store.integrity_check(), "ok");
  const auto back = store.read_channel({ChannelOwnerKind::kRun, 1}, "eta.WG1");
  ASSERT_TRUE(back.has_value());
  expect_bit_exact(back->values, old.values);
  sqlite::Connection raw(store.database_path());
  EXPECT_EQ(raw.query_int("SELECT data_hash IS NULL FROM channels WHERE id = 1"), 1);
  EXPECT_EQ(store.get_run(1)->version, 1) << "a run stored before schema version 5";
}

}  // namespace
}  // namespace basintwin::server
