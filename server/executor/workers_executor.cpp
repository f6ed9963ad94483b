#include "server/executor/workers_executor.hpp"

#include <string>

#include "server/common/log.hpp"
#include "server/executor/runs_text.hpp"

namespace basintwin::server {

WorkersRunExecutor::WorkersRunExecutor(Store& store, RunListener listener)
    : store_(store), listener_(std::move(listener)) {}

int WorkersRunExecutor::recover() {
  const auto requeued = store_.requeue_interrupted();
  if (!requeued.empty()) {
    log_line("executor", std::to_string(requeued.size()) +
                             " run(s) a local executor left RUNNING queued again for workers: " +
                             runs_text(store_, requeued));
  }
  log_line("executor", "workers backend: " + std::to_string(store_.count_queued()) +
                           " run(s) QUEUED for workers, " + std::to_string(store_.count_leased()) +
                           " out on leases");
  return static_cast<int>(requeued.size());
}

void WorkersRunExecutor::enqueue(std::int64_t) {}

bool WorkersRunExecutor::request_cancel(std::int64_t) { return false; }

void WorkersRunExecutor::shutdown(std::chrono::milliseconds) {}

int WorkersRunExecutor::running_count() const { return static_cast<int>(store_.count_leased()); }

}  // namespace basintwin::server
