// Subscriptions to run and batch updates (state and progress), for the watch calls of the
// transports. Callbacks are invoked on executor or request threads, one at a time per hub
// and in the order of the stored changes; they must return quickly (push into a queue,
// wake a stream) and must not block on the network.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <vector>

#include "server/storage/records.hpp"

namespace basintwin::server {

// Ends its subscription when destroyed or reset(). After reset() returns, the callback is
// not running and will not run again (unless called from inside the callback itself).
class Subscription {
 public:
  Subscription() = default;
  explicit Subscription(std::function<void()> cancel) : cancel_(std::move(cancel)) {}
  ~Subscription() { reset(); }
  Subscription(Subscription&& other) noexcept : cancel_(std::move(other.cancel_)) {
    other.cancel_ = nullptr;
  }
  Subscription& operator=(Subscription&& other) noexcept {
    if (this != &other) {
      reset();
      cancel_ = std::move(other.cancel_);
      other.cancel_ = nullptr;
    }
    return *this;
  }
  Subscription(const Subscription&) = delete;
  Subscription& operator=(const Subscription&) = delete;

  void reset() {
    if (cancel_) {
      auto cancel = std::move(cancel_);
      cancel_ = nullptr;
      cancel();
    }
  }
  bool active() const { return static_cast<bool>(cancel_); }

 private:
  std::function<void()> cancel_;
};

// Batches deleted together, with their runs (a retention's deletion or prune).
struct DeletedRecords {
  std::vector<std::int64_t> batch_ids;
  std::vector<std::int64_t> run_ids;
};

class WatchHub {
 public:
  using RunCallback = std::function<void(const RunRecord&)>;
  using BatchCallback = std::function<void(const BatchRecord&)>;
  using DeletedCallback = std::function<void(const DeletedRecords&)>;

  Subscription subscribe_run(std::int64_t run_id, RunCallback callback);
  Subscription subscribe_batch(std::int64_t batch_id, BatchCallback callback);
  // Every run and every batch, existing or created later: both callbacks get every
  // publish(); `on_deleted` (optional) every deletion.
  Subscription subscribe_all(RunCallback on_run, BatchCallback on_batch,
                             DeletedCallback on_deleted = {});
  bool has_run_watchers(std::int64_t run_id) const;
  // True when someone watches this batch, or everything.
  bool has_batch_watchers(std::int64_t batch_id) const;
  void publish(const RunRecord& run);
  void publish(const BatchRecord& batch);
  // To the subscribers of everything only (a deleted run or batch changes no more).
  void publish(const DeletedRecords& deleted);

 private:
  template <typename Callback>
  struct Entry {                 // one subscriber
    std::recursive_mutex mutex;  // held while the callback runs; reset() waits on it
    bool active = true;
    Callback callback;
  };
  using RunEntry = Entry<RunCallback>;
  using BatchEntry = Entry<BatchCallback>;
  // A subscriber to everything: its run and batch callbacks share one entry mutex, so they
  // run one at a time and one reset() ends both.
  struct AllEntry {
    std::recursive_mutex mutex;
    bool active = true;
    RunCallback on_run;
    BatchCallback on_batch;
    DeletedCallback on_deleted;
  };

  // Shared with the subscriptions (weakly), so a subscription may outlive the hub.
  struct State {
    std::mutex mutex;
    std::uint64_t next_id = 1;
    std::multimap<std::int64_t, std::pair<std::uint64_t, std::shared_ptr<RunEntry>>> runs;
    std::multimap<std::int64_t, std::pair<std::uint64_t, std::shared_ptr<BatchEntry>>> batches;
    std::map<std::uint64_t, std::shared_ptr<AllEntry>> all;
  };
  std::shared_ptr<State> state_ = std::make_shared<State>();
};

}  // namespace basintwin::server
