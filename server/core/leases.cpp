#include "server/core/leases.hpp"

#include <cmath>
#include <set>

#include "server/common/log.hpp"
#include "server/core/errors.hpp"
#include "server/core/listing.hpp"

namespace basintwin::server {

namespace {

ServiceError lease_error(const LeaseReply& reply) {
  switch (reply.status) {
    case LeaseStatus::kRejected:
      return ServiceError(ErrorCode::kFailedPrecondition, reply.reason);
    case LeaseStatus::kCancelled:
      return ServiceError(ErrorCode::kFailedPrecondition,
                          "lease_id: " + reply.reason + "; nothing more is stored for it",
                          "lease_id");
    default:
      return ServiceError(ErrorCode::kFailedPrecondition, "lease_id: " + reply.reason, "lease_id");
  }
}

std::string seconds_text(std::chrono::milliseconds ms) {
  return format_number(static_cast<double>(ms.count()) / 1e3);
}

}  // namespace

void Leases::renew_all() {
  const int renewed = store_.renew_all_leases();
  if (renewed > 0) {
    log_line("core", std::to_string(renewed) +
                         " run(s) RUNNING under a worker lease keep it (TTL renewed from now)");
  }
}

void Leases::start_reaper() {
  reaper_ = std::thread([this] { reaper_loop(); });
}

void Leases::stop_reaper() {
  {
    std::lock_guard lock(reaper_mutex_);
    reaper_stop_ = true;
  }
  reaper_wake_.notify_all();
  if (reaper_.joinable()) reaper_.join();
}

void Leases::reaper_loop() {
  std::unique_lock lock(reaper_mutex_);
  while (!reaper_stop_) {
    reaper_wake_.wait_for(lock, options_.reap_interval, [this] { return reaper_stop_; });
    if (reaper_stop_) break;
    lock.unlock();
    try {
      reap_expired();
    } catch (const std::exception& e) {
      log_line("core", std::string("lease reaper: ") + e.what());
    }
    lock.lock();
  }
}

int Leases::reap_expired() {
  const auto expired = store_.expire_leases(now_ms(), options_.max_attempts);
  for (const auto& lease : expired) {
    log_line("core", "run " + std::to_string(lease.run_id) + ": the lease of " +
                         (lease.worker.empty() ? std::string("its worker") : lease.worker) +
                         " expired (attempt " + std::to_string(lease.attempts) + " of " +
                         std::to_string(options_.max_attempts) + "); " +
                         (lease.requeued ? "queued again" : "FAILED"));
    if (lease.run) events_.run_changed(*lease.run);
    if (lease.requeued) events_.enqueue(lease.run_id);
  }
  return static_cast<int>(expired.size());
}

std::optional<WorkerLease> Leases::lease_run(std::optional<std::int64_t> run_id,
                                             const std::string& worker,
                                             std::optional<std::chrono::milliseconds> ttl) {
  const auto granted = ttl.value_or(options_.default_ttl);
  if (granted < options_.min_ttl || granted > options_.max_ttl) {
    throw invalid_argument(
        "lease_ttl_s", seconds_text(granted),
        "must be in [" + seconds_text(options_.min_ttl) + ", " + seconds_text(options_.max_ttl) +
            "] s, or 0 for the server's default of " + seconds_text(options_.default_ttl));
  }
  if (run_id && *run_id <= 0) {
    throw invalid_argument("run_id", std::to_string(*run_id), "must be > 0, or 0 for any run");
  }
  const LeaseOffer offer = store_.lease_run(run_id, worker, granted);
  switch (offer.status) {
    case LeaseOffer::Status::kNothingQueued:
      return std::nullopt;
    case LeaseOffer::Status::kNoSuchRun:
      throw not_found("run", *run_id);
    case LeaseOffer::Status::kNotQueued:
      throw ServiceError(ErrorCode::kFailedPrecondition,
                         "run_id = " + std::to_string(*run_id) + ": the run is " +
                             std::string(to_string(offer.state)) +
                             "; only a QUEUED run can be leased",
                         "run_id");
    case LeaseOffer::Status::kLeased:
      break;
  }
  events_.run_changed(offer.grant.run);
  return WorkerLease{offer.grant.run, offer.grant.lease_id, granted, offer.grant.expires_at};
}

LeaseState Leases::renew_lease(std::int64_t run_id, const std::string& lease_id,
                               std::optional<double> progress) {
  const LeaseReply reply = store_.renew_lease(run_id, lease_id, progress);
  if (reply.status == LeaseStatus::kCancelled) return LeaseState{true, 0};
  if (reply.status != LeaseStatus::kHeld) throw lease_error(reply);
  if (progress && reply.run) events_.run_changed(*reply.run);
  return LeaseState{false, reply.expires_at};
}

void Leases::stage_channels(std::int64_t run_id, const std::string& lease_id,
                            const std::vector<Channel>& channels) {
  std::set<std::string> names;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const Channel& channel = channels[c];
    const std::string field = "channels[" + std::to_string(c) + "]";
    if (channel.name.empty()) throw invalid_argument(field + ".channel", "''", "must not be empty");
    if (!names.insert(channel.name).second) {
      throw invalid_argument(field + ".channel", "'" + channel.name + "'", "appears twice");
    }
    if (!(channel.dt > 0.0) || !std::isfinite(channel.dt)) {
      throw invalid_argument(field + ".dt_s", format_number(channel.dt),
                             "must be finite and > 0 s");
    }
    if (!std::isfinite(channel.start_time)) {
      throw invalid_argument(field + ".start_time_s", format_number(channel.start_time),
                             "must be finite");
    }
  }
  const LeaseReply reply = store_.stage_channels(run_id, lease_id, channels, max_upload_samples_);
  if (reply.status == LeaseStatus::kRejected) throw too_large(reply.reason);
  if (reply.status != LeaseStatus::kHeld) throw lease_error(reply);
}

RunRecord Leases::complete_leased(std::int64_t run_id, const std::string& lease_id,
                                  const std::vector<std::string>& channel_names,
                                  const std::string& engine_version) {
  const LeaseReply reply = store_.complete_leased(run_id, lease_id, channel_names, engine_version);
  if (reply.status != LeaseStatus::kHeld || !reply.run) throw lease_error(reply);
  events_.run_changed(*reply.run);
  return *reply.run;
}

RunRecord Leases::fail_leased(std::int64_t run_id, const std::string& lease_id,
                              const std::string& error, bool give_back) {
  if (!give_back && error.empty()) {
    throw invalid_argument("error", "''", "a failed run needs the reason it failed");
  }
  const LeaseReply reply =
      store_.fail_leased(run_id, lease_id, error, give_back, options_.max_attempts);
  if (reply.status != LeaseStatus::kHeld || !reply.run) throw lease_error(reply);
  events_.run_changed(*reply.run);
  if (reply.run->state == RunState::kQueued) events_.enqueue(run_id);
  return *reply.run;
}

}  // namespace basintwin::server
