#include "server/core/service_options.hpp"

#include <stdexcept>
#include <string>

#include "server/core/errors.hpp"

namespace basintwin::server {

void validate(const ServiceOptions& options) {
  if (options.work_threads < 1 || options.work_threads > 256) {
    throw std::invalid_argument("work_threads = " + std::to_string(options.work_threads) +
                                " is out of range; allowed 1 to 256");
  }
  const auto& lease = options.lease;
  if (lease.min_ttl.count() < 1 || lease.max_ttl < lease.min_ttl ||
      lease.default_ttl < lease.min_ttl || lease.default_ttl > lease.max_ttl) {
    throw std::invalid_argument("lease.default_ttl = " + std::to_string(lease.default_ttl.count()) +
                                " ms must lie in [lease.min_ttl, lease.max_ttl] = [" +
                                std::to_string(lease.min_ttl.count()) + ", " +
                                std::to_string(lease.max_ttl.count()) +
                                "] ms, with min_ttl >= 1 ms");
  }
  if (lease.max_attempts < 1) {
    throw std::invalid_argument("lease.max_attempts = " + std::to_string(lease.max_attempts) +
                                " must be >= 1");
  }
  if (lease.reap_interval.count() < 1) {
    throw std::invalid_argument(
        "lease.reap_interval = " + std::to_string(lease.reap_interval.count()) + " ms must be > 0");
  }
  if (options.store.chunk_samples < 1) {
    throw std::invalid_argument(
        "store.chunk_samples = " + std::to_string(options.store.chunk_samples) + " must be >= 1");
  }
  if (options.max_queued_runs < 1) {
    throw std::invalid_argument("max_queued_runs = " + std::to_string(options.max_queued_runs) +
                                " must be >= 1");
  }
  if (options.max_run_samples < 1) {
    throw std::invalid_argument("max_run_samples = " + std::to_string(options.max_run_samples) +
                                " must be >= 1");
  }
  if (!(options.max_run_bytes >= 1.0)) {
    throw std::invalid_argument("max_run_bytes = " + format_number(options.max_run_bytes) +
                                " must be >= 1");
  }
  if (options.max_runs_per_batch < 1) {
    throw std::invalid_argument(
        "max_runs_per_batch = " + std::to_string(options.max_runs_per_batch) + " must be >= 1");
  }
  if (options.max_upload_samples < 1) {
    throw std::invalid_argument(
        "max_upload_samples = " + std::to_string(options.max_upload_samples) + " must be >= 1");
  }
  if (options.max_page_size < 1 || options.default_page_size < 1 ||
      options.default_page_size > options.max_page_size) {
    throw std::invalid_argument(
        "default_page_size = " + std::to_string(options.default_page_size) +
        " must be in [1, max_page_size = " + std::to_string(options.max_page_size) + "]");
  }
}

}  // namespace basintwin::server
