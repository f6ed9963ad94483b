// The batches table: reads, lists, groups, and the batch state kept in step with its members.
#include "server/storage/store_rows.hpp"

#include "server/storage/batch_state.hpp"

namespace basintwin::server {

using namespace store_rows;

std::optional<BatchRecord> Store::get_batch(std::int64_t batch_id) {
  return with_reader([&](sqlite::Connection& db) { return read_batch(db, batch_id); });
}

std::optional<BatchRecord> Store::get_batch_locked(std::int64_t batch_id) {
  return read_batch(connection_, batch_id);
}

namespace store_rows {

std::optional<BatchRecord> read_batch(sqlite::Connection& db, std::int64_t batch_id) {
  Statement select(db,
                   "SELECT id, kind, label, phases_json, group_count, request_json, state, "
                   "created_at, finished_at FROM batches WHERE id = ?");
  select.bind(1, batch_id);
  if (!select.step()) return std::nullopt;
  BatchRecord batch;
  batch.id = select.column_int(0);
  batch.kind = parse_batch_kind(select.column_text(1)).value_or(BatchKind::kSingle);
  batch.label = select.column_text(2);
  batch.phases_deg = phases_from_json(select.column_text(3));
  batch.group_count = static_cast<int>(select.column_int(4));
  batch.request_json = select.column_text(5);
  batch.state = parse_run_state(select.column_text(6)).value_or(RunState::kFailed);
  batch.created_at = select.column_int(7);
  batch.finished_at = select.column_optional_int(8);

  Statement members(db,
                    "SELECT id, progress FROM runs WHERE batch_id = ? "
                    "ORDER BY group_index, phase_deg, id");
  members.bind(1, batch_id);
  double progress_sum = 0.0;
  while (members.step()) {
    batch.run_ids.push_back(members.column_int(0));
    progress_sum += members.column_double(1);
  }
  const auto expected =
      static_cast<double>(batch.group_count) * static_cast<double>(batch.phases_deg.size());
  batch.progress = expected > 0 ? std::min(1.0, progress_sum / expected) : 0.0;
  return batch;
}

}  // namespace store_rows

std::vector<BatchRecord> Store::list_batches(const BatchFilter& filter, std::int64_t past_id,
                                             int limit, ListOrder order) {
  return with_reader([&](sqlite::Connection& db) {
    std::string sql =
        std::string("SELECT id FROM batches WHERE ") + id_bounds(order, past_id, filter.before_id);
    if (filter.state) sql += " AND state = ?2";
    if (filter.kind) sql += " AND kind = ?3";
    sql += id_order(order);
    sql += " LIMIT ?4";
    std::vector<std::int64_t> ids;
    {
      Statement select(db, sql);
      select.bind(1, past_id).bind(4, limit);
      if (filter.before_id) select.bind(6, *filter.before_id);
      if (filter.state) select.bind(2, to_string(*filter.state));
      if (filter.kind) select.bind(3, to_string(*filter.kind));
      while (select.step()) ids.push_back(select.column_int(0));
    }
    std::vector<BatchRecord> batches;
    for (const auto id : ids) {
      if (auto batch = read_batch(db, id)) batches.push_back(std::move(*batch));
    }
    return batches;
  });
}

std::vector<RunRecord> Store::group_runs(std::int64_t batch_id, int group_index) {
  return with_reader([&](sqlite::Connection& db) {
    Statement select(db, std::string("SELECT ") + kRunColumns +
                             " FROM runs WHERE batch_id = ? AND group_index = ? "
                             "ORDER BY phase_deg, id");
    select.bind(1, batch_id).bind(2, group_index);
    std::vector<RunRecord> runs;
    while (select.step()) runs.push_back(read_run(select));
    return runs;
  });
}

void Store::refresh_batch_locked(std::int64_t batch_id) {
  Statement batch(connection_, "SELECT kind, phases_json, group_count FROM batches WHERE id = ?");
  batch.bind(1, batch_id);
  if (!batch.step()) return;
  BatchCounts counts;
  counts.kind = parse_batch_kind(batch.column_text(0)).value_or(BatchKind::kSingle);
  counts.groups = batch.column_int(2);
  counts.expected_runs =
      static_cast<std::int64_t>(phases_from_json(batch.column_text(1)).size()) * counts.groups;
  {
    Statement select(connection_,
                     "SELECT state, COUNT(*) FROM runs WHERE batch_id = ? GROUP BY state");
    select.bind(1, batch_id);
    while (select.step()) {
      if (const auto state = parse_run_state(select.column_text(0))) {
        counts.runs[static_cast<std::size_t>(*state)] = select.column_int(1);
      }
    }
  }
  {
    Statement select(connection_,
                     "SELECT state, COUNT(*) FROM decompositions WHERE batch_id = ? GROUP BY "
                     "state");
    select.bind(1, batch_id);
    while (select.step()) {
      const std::string state = select.column_text(0);
      if (state == "SUCCEEDED") counts.decompositions_succeeded = select.column_int(1);
      if (state == "FAILED") counts.decompositions_failed = select.column_int(1);
    }
  }
  const RunState state = batch_state(counts);
  Statement update(connection_,
                   "UPDATE batches SET state = ?, finished_at = CASE WHEN ? THEN "
                   "COALESCE(finished_at, ?) ELSE NULL END WHERE id = ?");
  update.bind(1, to_string(state))
      .bind(2, is_terminal(state) ? 1 : 0)
      .bind(3, now_ms())
      .bind(4, batch_id)
      .run();
}

}  // namespace basintwin::server
