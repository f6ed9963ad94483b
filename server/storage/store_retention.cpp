// Deleting batches with everything they own, and choosing what a prune may delete.
#include "server/storage/store_rows.hpp"

namespace basintwin::server {

using namespace store_rows;

namespace {

// The runs of a batch and what holds it back from deletion by itself (not counting reuse).
std::optional<std::string> active_reason(sqlite::Connection& db, std::int64_t batch_id) {
  {
    Statement exists(db, "SELECT 1 FROM batches WHERE id = ?");
    exists.bind(1, batch_id);
    if (!exists.step()) return "no batch with that id";
  }
  {
    Statement active(db,
                     "SELECT id, state FROM runs WHERE batch_id = ? AND state IN ('QUEUED', "
                     "'RUNNING') ORDER BY id LIMIT 1");
    active.bind(1, batch_id);
    if (active.step()) {
      return "run " + std::to_string(active.column_int(0)) + " is " + active.column_text(1) +
             " (cancel it first)";
    }
  }
  {
    Statement pending(db,
                      "SELECT group_index FROM decompositions WHERE batch_id = ? AND state = "
                      "'PENDING' LIMIT 1");
    pending.bind(1, batch_id);
    if (pending.step()) {
      return "the decomposition of group " + std::to_string(pending.column_int(0)) +
             " is being computed";
    }
  }
  // A complete group without a decomposition is about to get one (the core computes it
  // as soon as the last member SUCCEEDED).
  Statement complete(db,
                     "SELECT r.group_index FROM runs r JOIN batches b ON b.id = r.batch_id "
                     "WHERE r.batch_id = ?1 AND b.kind <> 'single' AND r.state = 'SUCCEEDED' "
                     "AND NOT EXISTS (SELECT 1 FROM decompositions d WHERE d.batch_id = ?1 AND "
                     "d.group_index = r.group_index) GROUP BY r.group_index "
                     "HAVING COUNT(*) = json_array_length(MAX(b.phases_json)) LIMIT 1");
  complete.bind(1, batch_id);
  if (complete.step()) {
    return "group " + std::to_string(complete.column_int(0)) +
           " is complete and its decomposition is about to be computed";
  }
  return std::nullopt;
}

// Channels owned by the runs and decompositions of batch ?1.
constexpr const char* kBatchChannels =
    "SELECT id FROM channels WHERE (owner_kind = 'run' AND owner_id IN (SELECT id FROM runs "
    "WHERE batch_id = ?1)) OR (owner_kind = 'decomposition' AND owner_id IN (SELECT id FROM "
    "decompositions WHERE batch_id = ?1))";

}  // namespace

DeletionReport Store::delete_batches(const std::vector<std::int64_t>& batch_ids, bool dry_run,
                                     bool all_or_nothing) {
  DeletionReport report;
  report.dry_run = dry_run;
  std::lock_guard lock(mutex_);
  report.file_bytes_before = file_bytes();
  {
    Transaction transaction(connection_);
    const std::set<std::int64_t> wanted(batch_ids.begin(), batch_ids.end());
    std::map<std::int64_t, std::string> kept;
    for (const auto id : wanted) {
      if (auto reason = active_reason(connection_, id)) kept[id] = *reason;
    }
    // Reuse across batches: (reusing run, its batch, reused run, that run's batch).
    struct Reuse {
      std::int64_t run, batch, original, original_batch;
    };
    std::vector<Reuse> reuses;
    {
      Statement select(connection_,
                       "SELECT r.id, r.batch_id, o.id, o.batch_id FROM runs r JOIN runs o ON o.id "
                       "= r.reused_from WHERE r.batch_id <> o.batch_id");
      while (select.step()) {
        reuses.push_back({select.column_int(0), select.column_int(1), select.column_int(2),
                          select.column_int(3)});
      }
    }
    // A batch whose result a kept batch reuses is kept; keeping it may keep others.
    const auto going = [&](std::int64_t id) { return wanted.count(id) && !kept.count(id); };
    for (bool changed = true; changed;) {
      changed = false;
      for (const auto& reuse : reuses) {
        if (going(reuse.original_batch) && !going(reuse.batch)) {
          kept[reuse.original_batch] =
              "run " + std::to_string(reuse.run) + " of batch " + std::to_string(reuse.batch) +
              " (kept) reuses the result of its run " + std::to_string(reuse.original) +
              "; delete that batch too, or first";
          changed = true;
        }
      }
    }
    for (const auto& [id, reason] : kept) report.kept.push_back({id, reason});
    if (all_or_nothing && !kept.empty()) {
      report.file_bytes_after = report.file_bytes_before;
      return report;  // rolls back; nothing is deleted
    }
    for (const auto id : wanted) {
      if (!going(id)) continue;
      report.batch_ids.push_back(id);
      {
        Statement runs(connection_, "SELECT id FROM runs WHERE batch_id = ? ORDER BY id");
        runs.bind(1, id);
        while (runs.step()) report.run_ids.push_back(runs.column_int(0));
      }
      {
        Statement count(connection_, "SELECT COUNT(*) FROM decompositions WHERE batch_id = ?");
        count.bind(1, id);
        count.step();
        report.decompositions += static_cast<int>(count.column_int(0));
      }
      {
        Statement bytes(connection_,
                        std::string("SELECT COALESCE(SUM(length(data)), 0) FROM channel_chunks "
                                    "WHERE channel_id IN (") +
                            kBatchChannels + ")");
        bytes.bind(1, id);
        bytes.step();
        report.sample_bytes += bytes.column_int(0);
      }
      {
        Statement bytes(
            connection_,
            "SELECT COALESCE(SUM(length(data)), 0) FROM staged_channels WHERE run_id IN "
            "(SELECT id FROM runs WHERE batch_id = ?)");
        bytes.bind(1, id);
        bytes.step();
        report.sample_bytes += bytes.column_int(0);
      }
    }
    if (dry_run) {
      report.file_bytes_after = report.file_bytes_before;
      return report;  // the transaction rolls back: nothing was written
    }
    // A deleted run may reuse another deleted batch's run: the references are checked at
    // the commit, when both are gone (the setting ends with the transaction).
    connection_.exec("PRAGMA defer_foreign_keys=ON");
    for (const auto id : report.batch_ids) {
      for (const std::string& sql :
           {std::string("DELETE FROM channel_chunks WHERE channel_id IN (") + kBatchChannels + ")",
            std::string("DELETE FROM channels WHERE id IN (") + kBatchChannels + ")",
            std::string("DELETE FROM summaries WHERE decomposition_id IN (SELECT id FROM "
                        "decompositions WHERE batch_id = ?1)"),
            std::string("DELETE FROM decompositions WHERE batch_id = ?1"),
            std::string("DELETE FROM staged_channels WHERE run_id IN (SELECT id FROM runs WHERE "
                        "batch_id = ?1)"),
            std::string("DELETE FROM runs WHERE batch_id = ?1"),
            std::string("DELETE FROM batches WHERE id = ?1")}) {
        Statement statement(connection_, sql);
        statement.bind(1, id);
        statement.step();
      }
    }
    if (options_.on_batches_deleted) options_.on_batches_deleted();
    transaction.commit();
  }
  if (!report.batch_ids.empty()) {
    // Freed pages go back to the file system when the file has incremental vacuum (a no-op
    // otherwise: they are reused by later writes); the checkpoint folds the log back into the
    // file and truncates it.
    connection_.exec("PRAGMA incremental_vacuum");
    connection_.exec("PRAGMA wal_checkpoint(TRUNCATE)");
  }
  report.file_bytes_after = file_bytes();
  return report;
}

std::vector<std::int64_t> Store::prunable_batches(const PruneFilter& filter) {
  return with_reader([&](sqlite::Connection& db) {
    std::string sql = "SELECT id FROM batches WHERE state IN ('SUCCEEDED', 'FAILED', 'CANCELLED')";
    if (filter.created_before) sql += " AND created_at < " + std::to_string(*filter.created_before);
    if (!filter.states.empty()) {
      sql += " AND state IN (";
      for (std::size_t i = 0; i < filter.states.size(); ++i) {
        sql += std::string(i ? ", '" : "'") + std::string(to_string(filter.states[i])) + "'";
      }
      sql += ")";
    }
    if (!filter.batch_ids.empty()) {
      sql += " AND id IN (";
      for (std::size_t i = 0; i < filter.batch_ids.size(); ++i) {
        sql += (i ? ", " : "") + std::to_string(filter.batch_ids[i]);
      }
      sql += ")";
    }
    sql += " ORDER BY id";
    Statement select(db, sql);
    std::vector<std::int64_t> ids;
    while (select.step()) ids.push_back(select.column_int(0));
    return ids;
  });
}

}  // namespace basintwin::server
