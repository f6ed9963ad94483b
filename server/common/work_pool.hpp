// The service's pool for posted work that is not a run: decompositions and other
// background work. Runs go to the RunExecutor (server/core/run_executor.hpp), so a
// server whose runs execute on remote workers still decomposes its pairs here.
#pragma once

#include <atomic>
#include <boost/asio/thread_pool.hpp>
#include <functional>

namespace basintwin::server {

class WorkPool {
 public:
  // threads in [1, 256]; throws std::invalid_argument naming the value otherwise.
  explicit WorkPool(int threads);
  // Stops with no grace (work in flight finishes; nothing new starts).
  ~WorkPool();
  WorkPool(const WorkPool&) = delete;
  WorkPool& operator=(const WorkPool&) = delete;

  // Work posted before start() is dropped (the core finds it again at start-up).
  void start();
  // Runs work on the pool; exceptions are logged. Ignored before start() and once shutdown
  // has begun: such work must be found again at the next start.
  void post(std::function<void()> work);
  // Stops taking work, lets work in flight finish, joins the threads. Idempotent.
  void shutdown();

 private:
  boost::asio::thread_pool pool_;
  std::atomic<bool> started_{false};
  std::atomic<bool> stopping_{false};
  std::atomic<bool> joined_{false};
};

}  // namespace basintwin::server
