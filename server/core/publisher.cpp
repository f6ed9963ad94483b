#include "server/core/publisher.hpp"

#include <string>

#include "server/common/log.hpp"
#include "server/core/errors.hpp"

namespace basintwin::server {

bool Publisher::run_changed(const RunRecord& run) {
  std::lock_guard lock(publish_mutex_);
  const auto published = published_versions_.find(run.id);
  if (published != published_versions_.end()) {
    if (run.version <= published->second) return false;
  } else {
    // The first record of the run this process publishes, or a late one of a run whose end
    // was published (its entry is gone): the store says whether a newer write exists.
    const auto stored = store_.get_run(run.id);
    if (!stored || stored->version > run.version) return false;
  }
  if (is_terminal(run.state)) {
    if (published != published_versions_.end()) published_versions_.erase(published);
  } else if (published != published_versions_.end()) {
    published->second = run.version;
  } else {
    published_versions_.emplace(run.id, run.version);
  }
  log_state(run);
  hub_.publish(run);
  if (hub_.has_batch_watchers(run.batch_id)) publish_batch(run.batch_id);
  return true;
}

std::optional<RunRecord> Publisher::publish_new_run(std::int64_t run_id) {
  std::lock_guard lock(publish_mutex_);
  auto run = store_.get_run(run_id);
  if (!run) return std::nullopt;
  if (!is_terminal(run->state)) published_versions_[run_id] = run->version;
  if (hub_.has_run_watchers(run_id)) hub_.publish(*run);
  return run;
}

void Publisher::publish_batch(std::int64_t batch_id) {
  std::lock_guard lock(publish_mutex_);
  if (const auto batch = store_.get_batch(batch_id)) hub_.publish(*batch);
}

Subscription Publisher::watch_run(std::int64_t run_id, WatchHub::RunCallback callback) {
  std::lock_guard lock(publish_mutex_);
  const auto current = store_.get_run(run_id);
  if (!current) throw not_found("run", run_id);
  callback(*current);
  return hub_.subscribe_run(run_id, std::move(callback));
}

Subscription Publisher::watch_batch(std::int64_t batch_id, WatchHub::BatchCallback callback) {
  std::lock_guard lock(publish_mutex_);
  const auto current = store_.get_batch(batch_id);
  if (!current) throw not_found("batch", batch_id);
  callback(*current);
  return hub_.subscribe_batch(batch_id, std::move(callback));
}

Subscription Publisher::watch_all(WatchHub::RunCallback on_run, WatchHub::BatchCallback on_batch,
                                  WatchHub::DeletedCallback on_deleted) {
  return hub_.subscribe_all(std::move(on_run), std::move(on_batch), std::move(on_deleted));
}

void Publisher::publish_deleted(const DeletionReport& report) {
  if (report.dry_run || (report.batch_ids.empty() && report.run_ids.empty())) return;
  std::lock_guard lock(publish_mutex_);
  for (const auto id : report.run_ids) published_versions_.erase(id);
  hub_.publish(DeletedRecords{report.batch_ids, report.run_ids});
}

void Publisher::log_state(const RunRecord& run) {
  std::lock_guard lock(state_log_mutex_);
  const auto it = logged_states_.find(run.id);
  const bool known = it != logged_states_.end();
  if (known && it->second == run.state) return;
  std::string line = "run " + std::to_string(run.id) + " (" + run.case_name + ", phase " +
                     format_number(run.phase_deg) + ", batch " + std::to_string(run.batch_id) +
                     (run.group_index > 0 ? ", group " + std::to_string(run.group_index) : "") +
                     ") " + std::string(to_string(run.state));
  switch (run.state) {
    case RunState::kQueued:
      if (known && it->second == RunState::kRunning) line += " again";
      break;
    case RunState::kRunning:
      if (!run.lease_id.empty()) line += " on " + run.lease_worker;
      if (run.attempts > 1) line += ", attempt " + std::to_string(run.attempts);
      break;
    case RunState::kSucceeded:
      if (run.reused_from) {
        line += ": the result of run " + std::to_string(*run.reused_from) + " reused";
      } else if (run.source == RunSource::kMeasured) {
        line += ": measured, uploaded";
      } else if (run.started_at && run.finished_at) {
        line += " in " +
                format_number(static_cast<double>(*run.finished_at - *run.started_at) / 1000.0) +
                " s";
      }
      break;
    case RunState::kFailed:
      line += ": " + run.error;
      break;
    case RunState::kCancelled:
      break;
  }
  log_line("core", line);
  if (is_terminal(run.state)) {
    if (known) logged_states_.erase(it);
  } else if (known) {
    it->second = run.state;
  } else {
    logged_states_.emplace(run.id, run.state);
  }
}

}  // namespace basintwin::server
