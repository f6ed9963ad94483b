// The decompositions and summaries tables: claim, complete, fail, read.
#include "server/storage/store_rows.hpp"

namespace basintwin::server {

using namespace store_rows;

bool Store::claim_decomposition(std::int64_t batch_id, int group_index,
                                const std::vector<std::int64_t>& run_ids,
                                const std::vector<double>& phases_deg) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  Statement insert(connection_,
                   "INSERT OR IGNORE INTO decompositions (batch_id, group_index, state, "
                   "run_ids_json, phases_json, created_at) VALUES (?, ?, 'PENDING', ?, ?, ?)");
  insert.bind(1, batch_id)
      .bind(2, group_index)
      .bind(3, nlohmann::json(run_ids).dump())
      .bind(4, phases_to_json(phases_deg))
      .bind(5, now_ms())
      .run();
  const bool claimed = connection_.changes() == 1;
  if (claimed) refresh_batch_locked(batch_id);
  transaction.commit();
  return claimed;
}

void Store::complete_decomposition(std::int64_t batch_id, int group_index,
                                   const std::vector<Channel>& parts,
                                   const std::string& summary_json,
                                   const std::string& analyzer_version) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  Statement select(connection_,
                   "SELECT id FROM decompositions WHERE batch_id = ? AND group_index = ? AND "
                   "state = 'PENDING'");
  select.bind(1, batch_id).bind(2, group_index);
  if (!select.step()) {
    throw std::runtime_error("no pending decomposition for batch " + std::to_string(batch_id) +
                             " group " + std::to_string(group_index));
  }
  const std::int64_t id = select.column_int(0);
  Statement update(connection_,
                   "UPDATE decompositions SET state = 'SUCCEEDED', analyzer_version = ?, "
                   "finished_at = ? WHERE id = ?");
  update.bind(1, analyzer_version).bind(2, now_ms()).bind(3, id).run();
  Statement summary(connection_,
                    "INSERT INTO summaries (decomposition_id, summary_json) VALUES (?, ?)");
  summary.bind(1, id).bind(2, summary_json).run();
  insert_channels_locked({ChannelOwnerKind::kDecomposition, id}, parts);
  refresh_batch_locked(batch_id);
  transaction.commit();
}

void Store::fail_decomposition(std::int64_t batch_id, int group_index, const std::string& error) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  Statement update(connection_,
                   "UPDATE decompositions SET state = 'FAILED', error = ?, finished_at = ? "
                   "WHERE batch_id = ? AND group_index = ? AND state = 'PENDING'");
  update.bind(1, error).bind(2, now_ms()).bind(3, batch_id).bind(4, group_index).run();
  refresh_batch_locked(batch_id);
  transaction.commit();
}

int Store::discard_pending_decompositions() {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  connection_.exec("DELETE FROM decompositions WHERE state = 'PENDING'");
  const int count = connection_.changes();
  transaction.commit();
  return count;
}

std::optional<DecompositionRecord> Store::get_decomposition(std::int64_t batch_id,
                                                            int group_index) {
  return with_reader([&](sqlite::Connection& db) -> std::optional<DecompositionRecord> {
    Statement select(
        db, std::string(kDecompositionSelect) + "WHERE d.batch_id = ? AND d.group_index = ?");
    select.bind(1, batch_id).bind(2, group_index);
    if (!select.step()) return std::nullopt;
    return read_decomposition(select);
  });
}

std::vector<DecompositionRecord> Store::list_decompositions(std::int64_t batch_id) {
  return with_reader([&](sqlite::Connection& db) {
    Statement select(
        db, std::string(kDecompositionSelect) + "WHERE d.batch_id = ? ORDER BY d.group_index");
    select.bind(1, batch_id);
    std::vector<DecompositionRecord> records;
    while (select.step()) records.push_back(read_decomposition(select));
    return records;
  });
}

}  // namespace basintwin::server
