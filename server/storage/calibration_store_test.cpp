// The calibrations table on a real database file: the life cycle QUEUED -> RUNNING ->
// terminal with what each state carries, durability across reopen, the restart policy after a
// crash (requeued from the beginning, FAILED "interrupted" after max_attempts starts), and the
// migration of a version-3 database that keeps its runs and channels.
#include "server/storage/calibration_store.hpp"

#include <gtest/gtest.h>

#include "server/storage/schema.hpp"
#include "server/storage/sqlite.hpp"
#include "tests/testing/temp_dir.hpp"

namespace basintwin::server {
namespace {

using basintwin::testing::TempDirTest;

class CalibrationStoreTest : public TempDirTest {};

NewCalibration a_calibration(const std::string& floater = "spar-cal") {
  return {"spar fit", "label", R"({"name":"spar fit"})", "spar", floater};
}

TEST_F(CalibrationStoreTest, LifeCycleAndReopen) {
  std::int64_t id = 0;
  {
    Store store(temp_path());
    CalibrationStore calibrations(store);
    id = calibrations.insert(a_calibration());
    EXPECT_GT(id, 0);
    auto c = calibrations.get(id);
    ASSERT_TRUE(c);
    EXPECT_EQ(c->state, RunState::kQueued);
    EXPECT_EQ(c->calibrated_floater, "spar-cal");
    EXPECT_EQ(calibrations.queued_ids(), std::vector<std::int64_t>{id});
    EXPECT_FALSE(calibrations.update_progress(id, "{}"));  // not RUNNING yet
    EXPECT_TRUE(calibrations.mark_running(id));
    EXPECT_FALSE(calibrations.mark_running(id));
    EXPECT_TRUE(calibrations.update_progress(id, R"({"iteration":2})"));
    CalibrationOutcomeRecord outcome;
    outcome.state = RunState::kSucceeded;
    outcome.progress_json = R"({"iteration":3})";
    outcome.result_json = R"({"final_cost":1})";
    outcome.history_json = "[]";
    outcome.floater_json = R"({"id":"spar-cal"})";
    outcome.curves_json = "[]";
    EXPECT_TRUE(calibrations.finish(id, outcome));
    EXPECT_FALSE(calibrations.finish(id, outcome));  // terminal: never changes again
    EXPECT_FALSE(calibrations.cancel_queued(id));
    EXPECT_EQ(calibrations.find_by_floater("spar-cal"), id);
    EXPECT_FALSE(calibrations.find_by_floater("other"));
  }
  Store store(temp_path());
  CalibrationStore calibrations(store);
  const auto light = calibrations.get(id);
  ASSERT_TRUE(light);
  EXPECT_FALSE(light->result_json);  // without details: no result, no spec
  EXPECT_EQ(light->spec_json, "");
  const auto full = calibrations.get(id, true);
  ASSERT_TRUE(full);
  EXPECT_EQ(full->state, RunState::kSucceeded);
  EXPECT_EQ(full->attempts, 1);
  EXPECT_EQ(full->spec_json, R"({"name":"spar fit"})");
  EXPECT_EQ(full->progress_json, R"({"iteration":3})");
  EXPECT_EQ(*full->result_json, R"({"final_cost":1})");
  EXPECT_EQ(*full->floater_json, R"({"id":"spar-cal"})");
  EXPECT_TRUE(full->finished_at.has_value());
  EXPECT_EQ(calibrations.list(std::nullopt, 0, 10).size(), 1u);
  EXPECT_EQ(calibrations.list(RunState::kQueued, 0, 10).size(), 0u);
  EXPECT_EQ(calibrations.list(RunState::kSucceeded, id, 10).size(), 0u);
}

TEST_F(CalibrationStoreTest, CancelOnlyWhileQueued) {
  Store store(temp_path());
  CalibrationStore calibrations(store);
  const auto a = calibrations.insert(a_calibration("a"));
  EXPECT_TRUE(calibrations.cancel_queued(a));
  EXPECT_EQ(calibrations.get(a)->state, RunState::kCancelled);
  EXPECT_FALSE(calibrations.find_by_floater("a"));  // a cancelled fit does not hold its id
  const auto b = calibrations.insert(a_calibration("b"));
  ASSERT_TRUE(calibrations.mark_running(b));
  EXPECT_FALSE(calibrations.cancel_queued(b));
  EXPECT_TRUE(calibrations.requeue(b));
  EXPECT_EQ(calibrations.get(b)->state, RunState::kQueued);
}

TEST_F(CalibrationStoreTest, InterruptedFitsStartAgainThenFail) {
  Store store(temp_path());
  CalibrationStore calibrations(store);
  const auto id = calibrations.insert(a_calibration());
  // Started and interrupted twice: requeued each time (max_attempts 2 allows two starts).
  ASSERT_TRUE(calibrations.mark_running(id));
  EXPECT_EQ(calibrations.requeue_interrupted(2), std::vector<std::int64_t>{id});
  EXPECT_EQ(calibrations.get(id)->state, RunState::kQueued);
  ASSERT_TRUE(calibrations.mark_running(id));
  EXPECT_EQ(calibrations.get(id)->attempts, 2);
  EXPECT_TRUE(calibrations.requeue_interrupted(2).empty());
  const auto c = calibrations.get(id);
  EXPECT_EQ(c->state, RunState::kFailed);
  EXPECT_NE(c->error.find("interrupted"), std::string::npos) << c->error;
  EXPECT_NE(c->error.find("2 time(s)"), std::string::npos) << c->error;
}

TEST_F(CalibrationStoreTest, AVersionThreeDatabaseKeepsItsRuns) {
  {
    // A file as a version-3 build left it: a finished run.
    sqlite::Connection raw(temp_path() / kDatabaseFileName);
    raw.exec("PRAGMA journal_mode=WAL");
    for (int v = 0; v < 3; ++v) raw.exec(schema_migrations()[v]);
    raw.exec("PRAGMA user_version=3");
    raw.exec(
        "INSERT INTO batches (kind, label, phases_json, group_count, request_json, state, "
        "created_at) VALUES ('single', 'old', '[0.0]', 1, '{}', 'SUCCEEDED', 1)");
    raw.exec(
        "INSERT INTO runs (batch_id, group_index, case_name, phase_deg, source, spec_json, "
        "spec_hash, engine_version, state, progress, created_at, started_at, finished_at) "
        "VALUES (1, 0, 'F11', 0, 'SIMULATED', '{}', 'h', 'e1', 'SUCCEEDED', 1, 1, 1, 2)");
  }
  Store store(temp_path());
  EXPECT_EQ(store.schema_version(), Store::latest_schema_version());
  EXPECT_GE(Store::latest_schema_version(), 4) << "the calibrations table came with version 4";
  EXPECT_EQ(store.integrity_check(), "ok");
  ASSERT_TRUE(store.get_run(1));
  EXPECT_EQ(store.get_run(1)->case_name, "F11");
  CalibrationStore calibrations(store);
  EXPECT_EQ(calibrations.insert(a_calibration()), 1);
}

}  // namespace
}  // namespace basintwin::server
