// Worker leases (basintwin.v1.WorkerService; docs/workers.md): a remote worker leases a
// QUEUED run for a TTL, renews it while it runs, stages the run's channels and completes or
// fails it. The reaper ends expired leases: the run is QUEUED again, or FAILED after
// max_attempts.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "server/core/core_events.hpp"
#include "server/core/service_options.hpp"
#include "server/storage/store.hpp"

namespace basintwin::server {

// A run leased by a worker (WorkerService.LeaseRun).
struct WorkerLease {
  RunRecord run;
  std::string lease_id;
  // The lease's TTL and expiry [Unix ms]; the worker renews well before it.
  std::chrono::milliseconds ttl{0};
  TimestampMs expires_at = 0;
};

// A renewed lease (RenewLease, ReportProgress).
struct LeaseState {
  // The run was cancelled: the worker stops; nothing it sends is stored any more.
  bool cancelled = false;
  TimestampMs expires_at = 0;
};

class Leases {
 public:
  Leases(Store& store, const LeaseOptions& options, std::int64_t max_upload_samples,
         CoreEvents& events)
      : store_(store),
        options_(options),
        max_upload_samples_(max_upload_samples),
        events_(events) {}
  ~Leases() { stop_reaper(); }
  Leases(const Leases&) = delete;
  Leases& operator=(const Leases&) = delete;

  // Gives every lease its TTL again from now (workers could not renew while the server was
  // down) and logs how many.
  void renew_all();
  void start_reaper();
  void stop_reaper();

  // Leases the given QUEUED run (NOT_FOUND, or FAILED_PRECONDITION naming its state), or the
  // first QUEUED run (std::nullopt when none) to `worker` for ttl (absent: the default;
  // INVALID_ARGUMENT naming lease_ttl_s outside the allowed range).
  std::optional<WorkerLease> lease_run(std::optional<std::int64_t> run_id,
                                       const std::string& worker,
                                       std::optional<std::chrono::milliseconds> ttl);
  // Renews a lease and, when given, stores the run's progress. FAILED_PRECONDITION naming the
  // run and the lease when the lease is not (or no longer) the run's.
  LeaseState renew_lease(std::int64_t run_id, const std::string& lease_id,
                         std::optional<double> progress);
  // Stages output channels under a lease (replacing staged ones of the same names); they
  // become the run's channels at complete_leased. INVALID_ARGUMENT for a bad channel,
  // RESOURCE_EXHAUSTED past max_upload_samples, FAILED_PRECONDITION for a lost lease or a
  // cancelled run.
  void stage_channels(std::int64_t run_id, const std::string& lease_id,
                      const std::vector<Channel>& channels);
  // Completes a leased run with exactly the staged channels named, in that order.
  RunRecord complete_leased(std::int64_t run_id, const std::string& lease_id,
                            const std::vector<std::string>& channel_names,
                            const std::string& engine_version);
  // FAILED with the error, or, with give_back, QUEUED again for another worker.
  RunRecord fail_leased(std::int64_t run_id, const std::string& lease_id, const std::string& error,
                        bool give_back);
  // Ends expired leases (re-queued or FAILED after max_attempts). Returns how many it ended.
  int reap_expired();

 private:
  void reaper_loop();

  Store& store_;
  const LeaseOptions options_;
  const std::int64_t max_upload_samples_;
  CoreEvents& events_;
  std::mutex reaper_mutex_;
  std::condition_variable reaper_wake_;
  bool reaper_stop_ = false;
  std::thread reaper_;
};

}  // namespace basintwin::server
