// Worker leases on the runs table: lease, renew, stage, complete, fail, expire.
#include "server/storage/store_rows.hpp"

namespace basintwin::server {

using namespace store_rows;

void Store::drop_staged_locked(std::int64_t run_id) {
  Statement drop(connection_, "DELETE FROM staged_channels WHERE run_id = ?");
  drop.bind(1, run_id).run();
}

LeaseOffer Store::lease_run(std::optional<std::int64_t> run_id, const std::string& worker,
                            std::chrono::milliseconds ttl) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  LeaseOffer offer;
  std::int64_t id = 0;
  if (run_id) {
    Statement select(connection_, "SELECT state FROM runs WHERE id = ?");
    select.bind(1, *run_id);
    if (!select.step()) {
      offer.status = LeaseOffer::Status::kNoSuchRun;
      return offer;
    }
    offer.state = parse_run_state(select.column_text(0)).value_or(RunState::kFailed);
    if (offer.state != RunState::kQueued) {
      offer.status = LeaseOffer::Status::kNotQueued;
      return offer;
    }
    id = *run_id;
  } else {
    Statement select(connection_, "SELECT id FROM runs WHERE state = 'QUEUED' ORDER BY id LIMIT 1");
    if (!select.step()) {
      offer.status = LeaseOffer::Status::kNothingQueued;
      return offer;
    }
    id = select.column_int(0);
  }
  const TimestampMs now = now_ms();
  const std::string lease_id = new_lease_id();
  const TimestampMs expires_at = now + ttl.count();
  Statement update(connection_,
                   "UPDATE runs SET version = version + 1, state = 'RUNNING', started_at = ?, "
                   "progress = 0, attempts = attempts + 1, lease_id = ?, lease_worker = ?, "
                   "lease_expires_at = ?, lease_ttl_ms = ? WHERE id = ? AND state = 'QUEUED'" +
                       kReturningRun);
  update.bind(1, now)
      .bind(2, lease_id)
      .bind(3, worker)
      .bind(4, expires_at)
      .bind(5, static_cast<std::int64_t>(ttl.count()))
      .bind(6, id);
  auto run = step_returning_run(update);
  if (!run) {
    offer.status = LeaseOffer::Status::kNothingQueued;
    return offer;
  }
  drop_staged_locked(id);
  refresh_batch_locked(run->batch_id);
  offer.grant.run = std::move(*run);
  offer.grant.lease_id = lease_id;
  offer.grant.expires_at = expires_at;
  offer.status = LeaseOffer::Status::kLeased;
  offer.state = RunState::kRunning;
  transaction.commit();
  return offer;
}

LeaseReply Store::check_lease_locked(std::int64_t run_id, const std::string& lease_id,
                                     TimestampMs now) {
  LeaseReply reply;
  Statement select(connection_,
                   "SELECT state, lease_id, lease_expires_at, attempts FROM runs WHERE id = ?");
  select.bind(1, run_id);
  const std::string run = "run " + std::to_string(run_id);
  const std::string lease = "lease " + short_lease(lease_id) + "...";
  if (!select.step()) {
    reply.reason = "no run with id " + std::to_string(run_id);
    return reply;
  }
  const RunState state = parse_run_state(select.column_text(0)).value_or(RunState::kFailed);
  const std::string held = select.column_optional_text(1).value_or("");
  const auto expires_at = select.column_optional_int(2);
  const auto attempts = select.column_int(3);
  if (lease_id.empty() || held != lease_id) {
    if (state == RunState::kRunning && !held.empty()) {
      reply.reason = lease + " is not the lease of " + run +
                     ": it is held by a newer lease "
                     "(attempt " +
                     std::to_string(attempts) + "); this lease expired";
    } else if (state == RunState::kQueued) {
      reply.reason = lease + " of " + run + " expired and the run was queued again";
    } else {
      reply.reason =
          lease + " is not the lease of " + run + ", which is " + std::string(to_string(state));
    }
    return reply;
  }
  if (state == RunState::kCancelled) {
    reply.status = LeaseStatus::kCancelled;
    reply.reason = run + " was cancelled";
    return reply;
  }
  if (state != RunState::kRunning) {
    reply.reason = run + " is " + std::string(to_string(state)) + "; " + lease + " has ended";
    return reply;
  }
  if (!expires_at || *expires_at <= now) {
    reply.reason = lease + " of " + run + " expired " +
                   std::to_string(expires_at ? now - *expires_at : 0) +
                   " ms ago (it was not renewed in time)";
    return reply;
  }
  reply.status = LeaseStatus::kHeld;
  reply.expires_at = *expires_at;
  return reply;
}

LeaseReply Store::renew_lease(std::int64_t run_id, const std::string& lease_id,
                              std::optional<double> progress) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  const TimestampMs now = now_ms();
  LeaseReply reply = check_lease_locked(run_id, lease_id, now);
  if (reply.status != LeaseStatus::kHeld) return reply;
  Statement update(connection_,
                   "UPDATE runs SET version = version + 1, lease_expires_at = ? + lease_ttl_ms, "
                   "progress = COALESCE(?, progress) WHERE id = ?" +
                       kReturningRun);
  update.bind(1, now);
  if (progress && std::isfinite(*progress)) {
    update.bind(2, std::clamp(*progress, 0.0, 1.0));
  } else {
    update.bind_null(2);
  }
  update.bind(3, run_id);
  reply.run = step_returning_run(update);
  if (reply.run && reply.run->lease_expires_at) reply.expires_at = *reply.run->lease_expires_at;
  transaction.commit();
  return reply;
}

LeaseReply Store::stage_channels(std::int64_t run_id, const std::string& lease_id,
                                 const std::vector<Channel>& channels, std::int64_t max_samples) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  LeaseReply reply = check_lease_locked(run_id, lease_id, now_ms());
  if (reply.status != LeaseStatus::kHeld) return reply;
  std::set<std::string> replaced;
  std::int64_t adding = 0;
  for (const Channel& channel : channels) {
    replaced.insert(channel.name);
    adding += static_cast<std::int64_t>(channel.values.size());
  }
  std::int64_t kept = 0;
  {
    Statement staged(connection_,
                     "SELECT name, sample_count FROM staged_channels WHERE run_id = ? AND "
                     "lease_id = ?");
    staged.bind(1, run_id).bind(2, lease_id);
    while (staged.step()) {
      if (replaced.count(staged.column_text(0)) == 0) kept += staged.column_int(1);
    }
  }
  if (kept + adding > max_samples) {
    reply.status = LeaseStatus::kRejected;
    reply.staged_samples = kept;
    reply.reason = "run " + std::to_string(run_id) + " would have " +
                   std::to_string(kept + adding) + " staged samples; the limit is " +
                   std::to_string(max_samples) + " (the server's max_upload_samples)";
    return reply;
  }
  Statement insert(connection_,
                   "INSERT OR REPLACE INTO staged_channels (run_id, lease_id, name, start_time, "
                   "dt, sample_count, data) VALUES (?, ?, ?, ?, ?, ?, ?)");
  for (const Channel& channel : channels) {
    insert.reset();
    insert.bind(1, run_id)
        .bind(2, lease_id)
        .bind(3, channel.name)
        .bind(4, channel.start_time)
        .bind(5, channel.dt)
        .bind(6, static_cast<std::int64_t>(channel.values.size()))
        .bind_blob(7, encode_float64_le(channel.values))
        .run();
  }
  reply.staged_samples = kept + adding;
  transaction.commit();
  return reply;
}

LeaseReply Store::complete_leased(std::int64_t run_id, const std::string& lease_id,
                                  const std::vector<std::string>& channel_names,
                                  const std::string& engine_version) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  const TimestampMs now = now_ms();
  LeaseReply reply = check_lease_locked(run_id, lease_id, now);
  if (reply.status != LeaseStatus::kHeld) return reply;
  std::vector<Channel> channels;
  {
    Statement staged(connection_,
                     "SELECT name, start_time, dt, data FROM staged_channels WHERE run_id = ? AND "
                     "lease_id = ?");
    staged.bind(1, run_id).bind(2, lease_id);
    while (staged.step()) {
      Channel channel{staged.column_text(0), staged.column_double(1), staged.column_double(2), {}};
      append_decoded_float64_le(staged.column_blob(3), channel.values);
      channels.push_back(std::move(channel));
    }
  }
  // The run's channels in the order the worker names them (a local run's order).
  std::vector<Channel> ordered;
  std::string missing;
  for (const auto& name : channel_names) {
    const auto it = std::find_if(channels.begin(), channels.end(),
                                 [&](const Channel& c) { return c.name == name; });
    if (it == channels.end()) {
      missing += (missing.empty() ? "" : ", ") + name;
    } else {
      ordered.push_back(std::move(*it));
      channels.erase(it);
    }
  }
  if (!missing.empty() || !channels.empty()) {
    std::string extra;
    for (const auto& channel : channels) extra += (extra.empty() ? "" : ", ") + channel.name;
    reply.status = LeaseStatus::kRejected;
    reply.reason = "run " + std::to_string(run_id) + " cannot complete: " +
                   (missing.empty() ? "" : "channels named but not uploaded: " + missing) +
                   (!missing.empty() && !extra.empty() ? "; " : "") +
                   (extra.empty() ? "" : "channels uploaded but not named: " + extra);
    return reply;
  }
  Statement update(connection_,
                   "UPDATE runs SET version = version + 1, state = 'SUCCEEDED', progress = 1, "
                   "finished_at = ?, engine_version = CASE WHEN ? = '' THEN engine_version ELSE ? "
                   "END WHERE id = ? AND state = 'RUNNING' AND lease_id = ?" +
                       kReturningRun);
  update.bind(1, now)
      .bind(2, engine_version)
      .bind(3, engine_version)
      .bind(4, run_id)
      .bind(5, lease_id);
  reply.run = step_returning_run(update);
  insert_channels_locked({ChannelOwnerKind::kRun, run_id}, ordered);
  drop_staged_locked(run_id);
  if (reply.run) refresh_batch_locked(reply.run->batch_id);
  transaction.commit();
  return reply;
}

LeaseReply Store::fail_leased(std::int64_t run_id, const std::string& lease_id,
                              const std::string& error, bool give_back, int max_attempts) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  const TimestampMs now = now_ms();
  LeaseReply reply = check_lease_locked(run_id, lease_id, now);
  if (reply.status != LeaseStatus::kHeld) return reply;
  std::string failure = error;
  if (give_back) {
    Statement attempts(connection_, "SELECT attempts, lease_worker FROM runs WHERE id = ?");
    attempts.bind(1, run_id);
    attempts.step();
    if (attempts.column_int(0) >= max_attempts) {
      give_back = false;
      failure = "the run was started " + std::to_string(attempts.column_int(0)) +
                " times (max_attempts " + std::to_string(max_attempts) + ") and its last worker, " +
                attempts.column_text(1) + ", gave it back" +
                (error.empty() ? std::string() : ": " + error);
    }
  }
  if (give_back) {
    Statement update(connection_,
                     "UPDATE runs SET version = version + 1, state = 'QUEUED', progress = 0, "
                     "started_at = NULL, lease_id = NULL, lease_expires_at = NULL, lease_ttl_ms = "
                     "NULL WHERE id = ?" +
                         kReturningRun);
    update.bind(1, run_id);
    reply.run = step_returning_run(update);
  } else {
    Statement update(connection_,
                     "UPDATE runs SET version = version + 1, state = 'FAILED', error = ?, "
                     "finished_at = ? WHERE id = ?" +
                         kReturningRun);
    update.bind(1, failure).bind(2, now).bind(3, run_id);
    reply.run = step_returning_run(update);
  }
  drop_staged_locked(run_id);
  if (reply.run) refresh_batch_locked(reply.run->batch_id);
  transaction.commit();
  return reply;
}

std::vector<ExpiredLease> Store::expire_leases(TimestampMs now, int max_attempts) {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  std::vector<ExpiredLease> expired;
  std::vector<std::int64_t> batches;
  {
    Statement select(connection_,
                     "SELECT id, attempts, lease_worker, batch_id FROM runs WHERE state = "
                     "'RUNNING' AND lease_id IS NOT NULL AND lease_expires_at <= ? ORDER BY id");
    select.bind(1, now);
    while (select.step()) {
      ExpiredLease lease;
      lease.run_id = select.column_int(0);
      lease.attempts = static_cast<int>(select.column_int(1));
      lease.worker = select.column_text(2);
      lease.requeued = lease.attempts < max_attempts;
      expired.push_back(lease);
      batches.push_back(select.column_int(3));
    }
  }
  Statement requeue(connection_,
                    "UPDATE runs SET version = version + 1, state = 'QUEUED', progress = 0, "
                    "started_at = NULL, lease_id = NULL, lease_expires_at = NULL, lease_ttl_ms = "
                    "NULL WHERE id = ?" +
                        kReturningRun);
  Statement fail(connection_,
                 "UPDATE runs SET version = version + 1, state = 'FAILED', error = ?, "
                 "finished_at = ?, lease_expires_at = NULL WHERE id = ?" +
                     kReturningRun);
  for (auto& lease : expired) {
    if (lease.requeued) {
      requeue.reset();
      requeue.bind(1, lease.run_id);
      lease.run = step_returning_run(requeue);
    } else {
      fail.reset();
      fail.bind(1, "the run was started " + std::to_string(lease.attempts) +
                       " times (max_attempts " + std::to_string(max_attempts) +
                       ") and each time its worker stopped renewing its lease; the last "
                       "worker was " +
                       (lease.worker.empty() ? std::string("unnamed") : lease.worker))
          .bind(2, now)
          .bind(3, lease.run_id);
      lease.run = step_returning_run(fail);
    }
    drop_staged_locked(lease.run_id);
  }
  std::sort(batches.begin(), batches.end());
  batches.erase(std::unique(batches.begin(), batches.end()), batches.end());
  for (const auto batch_id : batches) refresh_batch_locked(batch_id);
  transaction.commit();
  return expired;
}

int Store::renew_all_leases() {
  std::lock_guard lock(mutex_);
  Transaction transaction(connection_);
  Statement update(connection_,
                   "UPDATE runs SET version = version + 1, lease_expires_at = ? + lease_ttl_ms "
                   "WHERE state = 'RUNNING' AND lease_id IS NOT NULL");
  update.bind(1, now_ms()).run();
  const int renewed = connection_.changes();
  connection_.exec(
      "DELETE FROM staged_channels WHERE NOT EXISTS (SELECT 1 FROM runs WHERE runs.id = "
      "staged_channels.run_id AND runs.state = 'RUNNING' AND runs.lease_id = "
      "staged_channels.lease_id)");
  transaction.commit();
  return renewed;
}

std::int64_t Store::count_leased() {
  return with_reader([&](sqlite::Connection& db) {
    return db.query_int(
        "SELECT COUNT(*) FROM runs WHERE state = 'RUNNING' AND lease_id IS NOT NULL");
  });
}

}  // namespace basintwin::server
