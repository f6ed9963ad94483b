// The publisher hands watchers the records store writes return, in version order: two writers
// of one run may hand their records over in either order, and a watcher must never see a run
// go back (RUNNING after SUCCEEDED, progress 0.2 after 0.6). Source: the ordering rule of
// server/core/publisher.hpp over RunRecord::version (server/storage/records.hpp), on a real
// SQLite store in a temporary directory.
#include "server/core/publisher.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "tests/testing/temp_dir.hpp"

namespace basintwin::server {
namespace {

using basintwin::testing::TempDirTest;

class PublisherTest : public TempDirTest {
 protected:
  std::int64_t queue_run() {
    NewRun run;
    run.case_name = "F11";
    run.spec_json = R"({"name":"F11"})";
    run.spec_hash = "hash-of-F11";
    run.engine_version = "engine-1";
    NewBatch batch;
    batch.phases_deg = {0};
    return store_.create_batch(batch, {run})->run_ids.at(0);
  }
  // What a watcher of the run saw: (state, progress, version) of each record it was handed.
  Subscription record(std::int64_t run_id) {
    return publisher_.watch_run(run_id, [this](const RunRecord& run) { seen_.push_back(run); });
  }
  std::vector<std::int64_t> seen_versions() const {
    std::vector<std::int64_t> versions;
    for (const auto& run : seen_) versions.push_back(run.version);
    return versions;
  }

  Store store_{temp_path()};
  Publisher publisher_{store_};
  std::vector<RunRecord> seen_;
};

TEST_F(PublisherTest, AnOlderRecordHandedOverLateIsDropped) {
  const auto id = queue_run();
  ASSERT_TRUE(publisher_.publish_new_run(id).has_value());
  const auto watching = record(id);
  const auto running = store_.mark_running(id);
  const auto at_20 = store_.update_progress(id, 0.2);
  const auto at_60 = store_.update_progress(id, 0.6);
  ASSERT_TRUE(running && at_20 && at_60);
  EXPECT_TRUE(publisher_.run_changed(*running));
  EXPECT_TRUE(publisher_.run_changed(*at_60));
  EXPECT_FALSE(publisher_.run_changed(*at_20)) << "progress 0.2 after 0.6";
  EXPECT_FALSE(publisher_.run_changed(*at_60)) << "the same record twice";
  EXPECT_EQ(seen_versions(), (std::vector<std::int64_t>{1, 2, 4}));
  EXPECT_EQ(seen_.back().progress, 0.6);
}

TEST_F(PublisherTest, ALateRecordOfARunWhoseEndWasPublishedIsDropped) {
  const auto id = queue_run();
  ASSERT_TRUE(publisher_.publish_new_run(id).has_value());
  const auto watching = record(id);
  const auto running = store_.mark_running(id);
  const auto progress = store_.update_progress(id, 0.5);
  const auto done = store_.complete_run(id, {}, "");
  ASSERT_TRUE(running && progress && done);
  EXPECT_TRUE(publisher_.run_changed(*running));
  EXPECT_TRUE(publisher_.run_changed(*done));
  // The end forgets the run's version; the store still knows the run is newer.
  EXPECT_FALSE(publisher_.run_changed(*progress)) << "RUNNING after SUCCEEDED";
  ASSERT_FALSE(seen_.empty());
  EXPECT_EQ(seen_.back().state, RunState::kSucceeded);
  EXPECT_EQ(seen_versions(), (std::vector<std::int64_t>{1, 2, 4}));
}

// A run this process never published (it was queued by an earlier server): its first record is
// checked against the store once, then ordered by the remembered version.
TEST_F(PublisherTest, TheFirstRecordOfARunQueuedEarlierIsCheckedAgainstTheStore) {
  const auto id = queue_run();
  const auto running = store_.mark_running(id);
  const auto progress = store_.update_progress(id, 0.5);
  ASSERT_TRUE(running && progress);
  const auto watching = record(id);  // the current record (version 3) at once
  EXPECT_FALSE(publisher_.run_changed(*running)) << "the store holds a newer write";
  const auto later = store_.update_progress(id, 0.7);
  EXPECT_TRUE(publisher_.run_changed(*later));
  EXPECT_FALSE(publisher_.run_changed(*progress));
  EXPECT_EQ(seen_versions(), (std::vector<std::int64_t>{3, 4}));
}

}  // namespace
}  // namespace basintwin::server
