#include "server/common/work_pool.hpp"

#include <boost/asio/post.hpp>
#include <stdexcept>
#include <string>

#include "server/common/log.hpp"

namespace basintwin::server {

namespace {

std::size_t checked_threads(int threads) {
  if (threads < 1 || threads > 256) {
    throw std::invalid_argument("work_threads = " + std::to_string(threads) +
                                " is out of range; allowed 1 to 256");
  }
  return static_cast<std::size_t>(threads);
}

}  // namespace

WorkPool::WorkPool(int threads) : pool_(checked_threads(threads)) {}

WorkPool::~WorkPool() { shutdown(); }

void WorkPool::start() { started_ = true; }

void WorkPool::post(std::function<void()> work) {
  if (!started_ || stopping_) return;
  boost::asio::post(pool_, [this, work = std::move(work)] {
    if (stopping_) return;
    try {
      work();
    } catch (const std::exception& e) {
      log_line("executor", std::string("background work failed: ") + e.what());
    } catch (...) {
      log_line("executor", "background work failed");
    }
  });
}

void WorkPool::shutdown() {
  stopping_ = true;
  if (joined_.exchange(true)) return;
  pool_.join();
}

}  // namespace basintwin::server
