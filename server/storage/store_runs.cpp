// The runs table: new batches and their runs, measured runs, state transitions, reads and the reuse
// lookup.
#include "server/storage/store_rows.hpp"

namespace basintwin::server {

using namespace store_rows;

std::optional<BatchRecord> Store::create_batch(const NewBatch& batch,
                                               const std::vector<NewRun>& runs,
                                               std::optional<std::int64_t> max_queued) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  if (max_queued) {
    const std::int64_t queued =
        connection_.query_int("SELECT COUNT(*) FROM runs WHERE state = 'QUEUED'");
    const auto fresh =
        std::count_if(runs.begin(), runs.end(), [](const NewRun& run) { return !run.reused_from; });
    if (queued + fresh > *max_queued) return std::nullopt;
  }
  const TimestampMs now = now_ms();
  Statement insert_batch(
      connection_,
      "INSERT INTO batches (kind, label, phases_json, group_count, request_json, "
      "state, created_at) VALUES (?, ?, ?, ?, ?, 'QUEUED', ?)");
  insert_batch.bind(1, to_string(batch.kind))
      .bind(2, batch.label)
      .bind(3, phases_to_json(batch.phases_deg))
      .bind(4, batch.group_count)
      .bind(5, batch.request_json)
      .bind(6, now)
      .run();
  const std::int64_t batch_id = connection_.last_insert_rowid();

  Statement insert_run(connection_,
                       "INSERT INTO runs (batch_id, group_index, case_name, phase_deg, source, "
                       "spec_json, spec_hash, engine_version, state, progress, created_at, "
                       "started_at, finished_at, reused_from) "
                       "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  for (const NewRun& run : runs) {
    const bool reused = run.reused_from.has_value();
    insert_run.reset();
    insert_run.bind(1, batch_id)
        .bind(2, run.group_index)
        .bind(3, run.case_name)
        .bind(4, run.phase_deg)
        .bind(5, to_string(run.source))
        .bind(6, run.spec_json)
        .bind(7, run.spec_hash)
        .bind(8, run.engine_version)
        .bind(9, reused ? "SUCCEEDED" : "QUEUED")
        .bind(10, reused ? 1.0 : 0.0)
        .bind(11, now)
        .bind(12, reused ? std::optional<TimestampMs>(now) : std::nullopt)
        .bind(13, reused ? std::optional<TimestampMs>(now) : std::nullopt)
        .bind(14, run.reused_from)
        .run();
  }
  refresh_batch_locked(batch_id);
  auto record = get_batch_locked(batch_id);
  transaction.commit();
  return record;
}

std::optional<std::int64_t> Store::insert_measured_run(std::int64_t batch_id, const NewRun& run,
                                                       const std::vector<Channel>& channels) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  Statement taken(connection_,
                  "SELECT COUNT(*) FROM runs WHERE batch_id = ? AND group_index = ? AND "
                  "phase_deg = ? AND state != 'CANCELLED'");
  taken.bind(1, batch_id).bind(2, run.group_index).bind(3, run.phase_deg);
  taken.step();
  if (taken.column_int(0) > 0) return std::nullopt;
  const TimestampMs now = now_ms();
  Statement insert(connection_,
                   "INSERT INTO runs (batch_id, group_index, case_name, phase_deg, source, "
                   "spec_json, spec_hash, engine_version, state, progress, created_at, "
                   "started_at, finished_at) "
                   "VALUES (?, ?, ?, ?, 'MEASURED', ?, ?, ?, 'SUCCEEDED', 1, ?, ?, ?)");
  insert.bind(1, batch_id)
      .bind(2, run.group_index)
      .bind(3, run.case_name)
      .bind(4, run.phase_deg)
      .bind(5, run.spec_json)
      .bind(6, run.spec_hash)
      .bind(7, run.engine_version)
      .bind(8, now)
      .bind(9, now)
      .bind(10, now)
      .run();
  const std::int64_t run_id = connection_.last_insert_rowid();
  insert_channels_locked({ChannelOwnerKind::kRun, run_id}, channels);
  refresh_batch_locked(batch_id);
  transaction.commit();
  return run_id;
}

std::int64_t Store::count_queued() {
  return with_reader([&](sqlite::Connection& db) {
    return db.query_int("SELECT COUNT(*) FROM runs WHERE state = 'QUEUED'");
  });
}

std::vector<std::int64_t> Store::queued_run_ids() {
  return with_reader([&](sqlite::Connection& db) {
    Statement select(db, "SELECT id FROM runs WHERE state = 'QUEUED' ORDER BY id");
    std::vector<std::int64_t> ids;
    while (select.step()) ids.push_back(select.column_int(0));
    return ids;
  });
}

std::vector<std::int64_t> Store::requeue_interrupted() {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  std::vector<std::int64_t> ids;
  std::set<std::int64_t> batches;
  {
    Statement select(connection_,
                     "SELECT id, batch_id FROM runs WHERE state = 'RUNNING' AND lease_id IS NULL "
                     "ORDER BY id");
    while (select.step()) {
      ids.push_back(select.column_int(0));
      batches.insert(select.column_int(1));
    }
  }
  connection_.exec(
      "UPDATE runs SET version = version + 1, state = 'QUEUED', progress = 0, started_at = NULL "
      "WHERE state = 'RUNNING' AND lease_id IS NULL");
  for (const auto batch_id : batches) refresh_batch_locked(batch_id);
  transaction.commit();
  return ids;
}

std::optional<RunRecord> Store::transition_locked(std::int64_t run_id,
                                                  const std::string& sql_update,
                                                  const std::string& error) {
  Transaction transaction(connection_);
  Statement update(connection_, sql_update + kReturningRun);
  update.bind(1, now_ms()).bind(2, run_id).bind(3, error);
  auto run = step_returning_run(update);
  if (!run) return std::nullopt;
  drop_staged_locked(run_id);
  refresh_batch_locked(run->batch_id);
  transaction.commit();
  return run;
}

// Each transition binds ?1 = now [Unix ms], ?2 = the run id and ?3 = an error text (empty when
// the state has none); a statement that needs no time or error says "?1 IS NOT NULL" or
// ignores ?3.
std::optional<RunRecord> Store::mark_running(std::int64_t run_id) {
  std::lock_guard lock(mutex_);
  return transition_locked(
      run_id,
      "UPDATE runs SET version = version + 1, state = 'RUNNING', started_at = ?1, progress = 0, "
      "attempts = attempts + 1, lease_id = NULL, lease_worker = '', lease_expires_at = NULL, "
      "lease_ttl_ms = NULL WHERE id = ?2 AND state = 'QUEUED' AND ?3 IS NOT NULL");
}

std::optional<RunRecord> Store::update_progress(std::int64_t run_id, double fraction) {
  std::lock_guard lock(mutex_);
  const double clamped = std::clamp(fraction, 0.0, 1.0);
  Statement update(connection_,
                   "UPDATE runs SET version = version + 1, progress = ? WHERE id = ? AND state = "
                   "'RUNNING'" +
                       kReturningRun);
  update.bind(1, clamped).bind(2, run_id);
  return step_returning_run(update);
}

std::optional<RunRecord> Store::complete_run(std::int64_t run_id,
                                             const std::vector<Channel>& channels,
                                             const std::string& engine_version) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  Statement update(connection_,
                   "UPDATE runs SET version = version + 1, state = 'SUCCEEDED', progress = 1, "
                   "finished_at = ?, engine_version = CASE WHEN ? = '' THEN engine_version ELSE ? "
                   "END WHERE id = ? AND state = 'RUNNING'" +
                       kReturningRun);
  update.bind(1, now_ms()).bind(2, engine_version).bind(3, engine_version).bind(4, run_id);
  auto run = step_returning_run(update);
  if (!run) return std::nullopt;
  insert_channels_locked({ChannelOwnerKind::kRun, run_id}, channels);
  refresh_batch_locked(run->batch_id);
  transaction.commit();
  return run;
}

std::optional<RunRecord> Store::fail_run(std::int64_t run_id, const std::string& error) {
  std::lock_guard lock(mutex_);
  return transition_locked(run_id,
                           "UPDATE runs SET version = version + 1, state = 'FAILED', error = ?3, "
                           "finished_at = ?1 WHERE id = ?2 AND state = 'RUNNING'",
                           error);
}

std::optional<RunRecord> Store::cancel_run(std::int64_t run_id) {
  std::lock_guard lock(mutex_);
  return transition_locked(run_id,
                           "UPDATE runs SET version = version + 1, state = 'CANCELLED', "
                           "finished_at = ?1 WHERE id = ?2 AND state IN ('QUEUED', 'RUNNING') "
                           "AND ?3 IS NOT NULL");
}

std::optional<RunRecord> Store::requeue_run(std::int64_t run_id) {
  std::lock_guard lock(mutex_);
  return transition_locked(run_id,
                           "UPDATE runs SET version = version + 1, state = 'QUEUED', progress = 0, "
                           "started_at = NULL WHERE ?1 IS NOT NULL AND id = ?2 AND state = "
                           "'RUNNING' AND ?3 IS NOT NULL");
}

std::optional<RunRecord> Store::fail_active(std::int64_t run_id, const std::string& error) {
  std::lock_guard lock(mutex_);
  return transition_locked(run_id,
                           "UPDATE runs SET version = version + 1, state = 'FAILED', error = ?3, "
                           "finished_at = ?1 WHERE id = ?2 AND state IN ('QUEUED', 'RUNNING')",
                           error);
}

std::optional<RunRecord> Store::set_executor_job(std::int64_t run_id, const std::string& job) {
  std::lock_guard lock(mutex_);
  Statement update(
      connection_,
      "UPDATE runs SET version = version + 1, executor_job = ? WHERE id = ?" + kReturningRun);
  update.bind(1, job).bind(2, run_id);
  return step_returning_run(update);
}

std::vector<RunRecord> Store::runs_with_executor_job() {
  return with_reader([&](sqlite::Connection& db) {
    Statement select(db, std::string("SELECT ") + kRunColumns +
                             " FROM runs WHERE executor_job != '' AND state IN "
                             "('QUEUED', 'RUNNING') ORDER BY id");
    std::vector<RunRecord> runs;
    while (select.step()) runs.push_back(read_run(select));
    return runs;
  });
}

std::optional<RunRecord> Store::get_run(std::int64_t run_id) {
  return with_reader([&](sqlite::Connection& db) -> std::optional<RunRecord> {
    Statement select(db, std::string("SELECT ") + kRunColumns + " FROM runs WHERE id = ?");
    select.bind(1, run_id);
    if (!select.step()) return std::nullopt;
    return read_run(select);
  });
}

std::vector<RunRecord> Store::list_runs(const RunFilter& filter, std::int64_t past_id, int limit,
                                        ListOrder order) {
  return with_reader([&](sqlite::Connection& db) {
    std::string sql = std::string("SELECT ") + kRunColumns + " FROM runs WHERE " +
                      id_bounds(order, past_id, filter.before_id);
    if (filter.state) sql += " AND state = ?2";
    if (filter.batch_id) sql += " AND batch_id = ?3";
    if (filter.case_name) sql += " AND case_name = ?4";
    sql += id_order(order);
    sql += " LIMIT ?5";
    Statement select(db, sql);
    select.bind(1, past_id).bind(5, limit);
    if (filter.before_id) select.bind(6, *filter.before_id);
    if (filter.state) select.bind(2, to_string(*filter.state));
    if (filter.batch_id) select.bind(3, *filter.batch_id);
    if (filter.case_name) select.bind(4, *filter.case_name);
    std::vector<RunRecord> runs;
    while (select.step()) runs.push_back(read_run(select));
    return runs;
  });
}

std::optional<std::int64_t> Store::find_reusable_run(const std::string& spec_hash,
                                                     const std::string& engine_version,
                                                     const std::string& spec_json) {
  return with_reader([&](sqlite::Connection& db) -> std::optional<std::int64_t> {
    // The hash narrows the search through the index; comparing the full canonical text as
    // well makes a hash collision harmless.
    Statement select(db,
                     "SELECT id FROM runs WHERE spec_hash = ? AND engine_version = ? AND state = "
                     "'SUCCEEDED' AND source = 'SIMULATED' AND reused_from IS NULL AND spec_json = "
                     "? ORDER BY id LIMIT 1");
    select.bind(1, spec_hash).bind(2, engine_version).bind(3, spec_json);
    if (!select.step()) return std::nullopt;
    return select.column_int(0);
  });
}

}  // namespace basintwin::server
