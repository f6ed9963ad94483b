#include "server/core/watch.hpp"

#include <vector>

#include "server/common/log.hpp"

namespace basintwin::server {

namespace {

template <typename State, typename Map, typename Entry>
std::function<void()> unsubscriber(const std::shared_ptr<State>& state, Map State::*map,
                                   std::int64_t key, std::uint64_t id,
                                   std::shared_ptr<Entry> entry) {
  return [weak = std::weak_ptr<State>(state), map, key, id, entry] {
    if (const auto alive = weak.lock()) {
      std::lock_guard lock(alive->mutex);
      auto& subscribers = (*alive).*map;
      const auto [first, last] = subscribers.equal_range(key);
      for (auto it = first; it != last; ++it) {
        if (it->second.first == id) {
          subscribers.erase(it);
          break;
        }
      }
    }
    std::lock_guard lock(entry->mutex);  // waits for a callback in flight
    entry->active = false;
  };
}

template <typename Entry, typename Record>
void deliver(const std::vector<std::shared_ptr<Entry>>& entries, const Record& record) {
  for (const auto& entry : entries) {
    std::lock_guard lock(entry->mutex);
    if (!entry->active) continue;
    try {
      entry->callback(record);
    } catch (const std::exception& e) {
      log_line("watch", std::string("a watcher's callback failed: ") + e.what());
    } catch (...) {
      log_line("watch", "a watcher's callback failed");
    }
  }
}

}  // namespace

Subscription WatchHub::subscribe_run(std::int64_t run_id, RunCallback callback) {
  auto entry = std::make_shared<RunEntry>();
  entry->callback = std::move(callback);
  std::lock_guard lock(state_->mutex);
  const std::uint64_t id = state_->next_id++;
  state_->runs.emplace(run_id, std::make_pair(id, entry));
  return Subscription(unsubscriber(state_, &State::runs, run_id, id, entry));
}

Subscription WatchHub::subscribe_batch(std::int64_t batch_id, BatchCallback callback) {
  auto entry = std::make_shared<BatchEntry>();
  entry->callback = std::move(callback);
  std::lock_guard lock(state_->mutex);
  const std::uint64_t id = state_->next_id++;
  state_->batches.emplace(batch_id, std::make_pair(id, entry));
  return Subscription(unsubscriber(state_, &State::batches, batch_id, id, entry));
}

Subscription WatchHub::subscribe_all(RunCallback on_run, BatchCallback on_batch,
                                     DeletedCallback on_deleted) {
  auto entry = std::make_shared<AllEntry>();
  entry->on_run = std::move(on_run);
  entry->on_batch = std::move(on_batch);
  entry->on_deleted = std::move(on_deleted);
  std::lock_guard lock(state_->mutex);
  const std::uint64_t id = state_->next_id++;
  state_->all.emplace(id, entry);
  return Subscription([weak = std::weak_ptr<State>(state_), id, entry] {
    if (const auto alive = weak.lock()) {
      std::lock_guard lock(alive->mutex);
      alive->all.erase(id);
    }
    std::lock_guard lock(entry->mutex);  // waits for a callback in flight
    entry->active = false;
  });
}

bool WatchHub::has_run_watchers(std::int64_t run_id) const {
  std::lock_guard lock(state_->mutex);
  return state_->runs.count(run_id) > 0 || !state_->all.empty();
}

bool WatchHub::has_batch_watchers(std::int64_t batch_id) const {
  std::lock_guard lock(state_->mutex);
  return state_->batches.count(batch_id) > 0 || !state_->all.empty();
}

namespace {

template <typename Entries, typename Member, typename Record>
void deliver_all(const Entries& entries, Member member, const Record& record) {
  for (const auto& entry : entries) {
    std::lock_guard lock(entry->mutex);
    if (!entry->active || !((*entry).*member)) continue;
    try {
      ((*entry).*member)(record);
    } catch (const std::exception& e) {
      log_line("watch", std::string("a watcher's callback failed: ") + e.what());
    } catch (...) {
      log_line("watch", "a watcher's callback failed");
    }
  }
}

}  // namespace

void WatchHub::publish(const RunRecord& run) {
  std::vector<std::shared_ptr<RunEntry>> entries;
  std::vector<std::shared_ptr<AllEntry>> all;
  {
    std::lock_guard lock(state_->mutex);
    const auto [first, last] = state_->runs.equal_range(run.id);
    for (auto it = first; it != last; ++it) entries.push_back(it->second.second);
    for (const auto& [id, entry] : state_->all) all.push_back(entry);
  }
  deliver(entries, run);
  deliver_all(all, &AllEntry::on_run, run);
}

void WatchHub::publish(const BatchRecord& batch) {
  std::vector<std::shared_ptr<BatchEntry>> entries;
  std::vector<std::shared_ptr<AllEntry>> all;
  {
    std::lock_guard lock(state_->mutex);
    const auto [first, last] = state_->batches.equal_range(batch.id);
    for (auto it = first; it != last; ++it) entries.push_back(it->second.second);
    for (const auto& [id, entry] : state_->all) all.push_back(entry);
  }
  deliver(entries, batch);
  deliver_all(all, &AllEntry::on_batch, batch);
}

void WatchHub::publish(const DeletedRecords& deleted) {
  std::vector<std::shared_ptr<AllEntry>> all;
  {
    std::lock_guard lock(state_->mutex);
    for (const auto& [id, entry] : state_->all) all.push_back(entry);
  }
  deliver_all(all, &AllEntry::on_deleted, deleted);
}

}  // namespace basintwin::server
