// The service core's options: the limits it applies to requests and the settings of its
// worker leases, pool and store (docs/server.md: each is a `serve` flag).
#pragma once

#include <chrono>
#include <cstdint>

#include "server/storage/store.hpp"

namespace basintwin::server {

// Worker leases (basintwin.v1.WorkerService, docs/workers.md).
struct LeaseOptions {
  // TTL of a lease when the worker asks for none, and the range a worker may ask for.
  std::chrono::milliseconds default_ttl{30000};
  std::chrono::milliseconds min_ttl{1000};
  std::chrono::milliseconds max_ttl{3600000};
  // Most times a run is started before an expired lease makes it FAILED. >= 1.
  int max_attempts = 3;
  // How often the reaper looks for expired leases. > 0.
  std::chrono::milliseconds reap_interval{500};
};

struct ServiceOptions {
  // Threads of the pool for decompositions and other posted work. In [1, 256].
  int work_threads = 2;
  LeaseOptions lease = {};
  StoreOptions store = {};
  // Most QUEUED runs at once; a submission that would pass it is RESOURCE_EXHAUSTED. >= 1.
  std::int64_t max_queued_runs = 10000;
  // Most runs one submission may create (a sweep's expansion included). >= 1.
  int max_runs_per_batch = 512;
  // Most samples, over all channels, in one measured upload (8 bytes each): 2^25 samples
  // = 256 MiB. Larger uploads are RESOURCE_EXHAUSTED. >= 1.
  std::int64_t max_upload_samples = std::int64_t{1} << 25;
  // Admission: the largest run the server queues, by the engine's estimate from the spec
  // (RunEngine::estimate; docs/server.md, "Admission"): output samples over all channels and
  // estimated peak memory [B]. A run past either is INVALID_ARGUMENT naming the fields that
  // set its size. >= 1. The defaults admit every catalogue case up to the schema's limits of
  // duration (3600 s) at its own output rate, and the 2000 Hz limit for 60 s runs.
  std::int64_t max_run_samples = 50'000'000;
  double max_run_bytes = 2e9;
  // Page size when a list request gives 0, and the largest allowed.
  int default_page_size = 50;
  int max_page_size = 1000;
};

// Throws std::invalid_argument naming the field, its value and the allowed range.
void validate(const ServiceOptions& options);

}  // namespace basintwin::server
