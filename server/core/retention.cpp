#include "server/core/retention.hpp"

#include <cmath>
#include <cstdio>
#include <set>

#include "server/common/log.hpp"
#include "server/core/errors.hpp"
#include "server/core/listing.hpp"

namespace basintwin::server {

namespace {

std::string megabytes(std::int64_t bytes) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f MB", static_cast<double>(bytes) / 1e6);
  return text;
}

std::string id_list(const std::vector<std::int64_t>& ids) {
  std::string text;
  for (const auto id : ids) text += (text.empty() ? "" : ", ") + std::to_string(id);
  return text;
}

}  // namespace

void Retention::log_deletion(const DeletionReport& report, const std::string& what) {
  if (report.dry_run || report.batch_ids.empty()) return;
  log_line("core", what + " deleted batch(es) " + id_list(report.batch_ids) + " (" +
                       std::to_string(report.run_ids.size()) + " runs, " +
                       std::to_string(report.decompositions) + " decompositions, " +
                       megabytes(report.sample_bytes) + " of samples; file " +
                       megabytes(report.file_bytes_before) + " -> " +
                       megabytes(report.file_bytes_after) + ")");
}

DeletionReport Retention::delete_runs(const DeleteRequest& request) {
  if (request.run_ids.empty() && request.batch_ids.empty()) {
    throw invalid_argument("run_ids, batch_ids", "both empty",
                           "name at least one run or batch to delete");
  }
  for (const auto& [field, ids] :
       {std::pair{"run_ids", &request.run_ids}, std::pair{"batch_ids", &request.batch_ids}}) {
    for (const auto id : *ids) {
      if (id <= 0) throw invalid_argument(field, std::to_string(id), "ids are > 0");
    }
  }
  std::set<std::int64_t> batches(request.batch_ids.begin(), request.batch_ids.end());
  for (const auto id : batches) (void)existing_batch(store_, id);  // NOT_FOUND for an unknown one
  const std::set<std::int64_t> named_runs(request.run_ids.begin(), request.run_ids.end());
  for (const auto id : named_runs) {
    const RunRecord run = existing_run(store_, id);
    if (batches.count(run.batch_id)) continue;
    const BatchRecord batch = existing_batch(store_, run.batch_id);
    std::vector<std::int64_t> missing;
    for (const auto member : batch.run_ids) {
      if (!named_runs.count(member)) missing.push_back(member);
    }
    if (!missing.empty()) {
      throw ServiceError(ErrorCode::kFailedPrecondition,
                         "run_ids: run " + std::to_string(id) + " is one of the " +
                             std::to_string(batch.run_ids.size()) + " runs of batch " +
                             std::to_string(batch.id) + " (" + std::string(to_string(batch.kind)) +
                             ": runs " + id_list(batch.run_ids) + "), and " +
                             (missing.size() == 1 ? "run " : "runs ") + id_list(missing) +
                             (missing.size() == 1 ? " is" : " are") +
                             " not named; a batch is deleted whole, never split: name the batch "
                             "(batch_ids) or all of its runs",
                         "run_ids");
    }
    batches.insert(run.batch_id);
  }
  const std::vector<std::int64_t> ids(batches.begin(), batches.end());
  DeletionReport report = store_.delete_batches(ids, request.dry_run, true);
  if (!report.kept.empty()) {
    std::string reasons;
    for (const auto& kept : report.kept) {
      reasons += (reasons.empty() ? "" : "; ") + std::string("batch ") +
                 std::to_string(kept.batch_id) + ": " + kept.reason;
    }
    throw ServiceError(ErrorCode::kFailedPrecondition, "nothing was deleted: " + reasons,
                       "batch_ids");
  }
  log_deletion(report, "delete:");
  return report;
}

DeletionReport Retention::prune(const PruneRequest& request) {
  if (!request.older_than_s && request.states.empty() && request.batch_ids.empty()) {
    throw invalid_argument("older_than_s, states, batch_ids", "all unset",
                           "give at least one criterion: prune never deletes everything unasked");
  }
  PruneFilter filter;
  if (request.older_than_s) {
    if (!std::isfinite(*request.older_than_s) || *request.older_than_s < 0.0) {
      throw invalid_argument("older_than_s", format_number(*request.older_than_s),
                             "must be a finite age >= 0 s");
    }
    filter.created_before = now_ms() - static_cast<TimestampMs>(*request.older_than_s * 1000.0);
  }
  for (std::size_t i = 0; i < request.states.size(); ++i) {
    if (!is_terminal(request.states[i])) {
      throw invalid_argument("states[" + std::to_string(i) + "]",
                             std::string(to_string(request.states[i])),
                             "allowed SUCCEEDED, FAILED, CANCELLED: active batches are never "
                             "pruned (cancel them first)");
    }
  }
  filter.states = request.states;
  for (const auto id : request.batch_ids) {
    if (id <= 0) throw invalid_argument("batch_ids", std::to_string(id), "ids are > 0");
  }
  filter.batch_ids = request.batch_ids;
  DeletionReport report = store_.delete_batches(store_.prunable_batches(filter), request.dry_run);
  log_deletion(report, "prune:");
  return report;
}

}  // namespace basintwin::server
