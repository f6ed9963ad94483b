// The outgoing queue of one server-sent-event stream. A stream's client may read slower
// than runs change; rather than a backlog, the queue keeps at most one pending event per
// key (a run or a batch id): a newer event of a key replaces the pending one in place, so
// the client always gets the latest state, in the order the keys first became pending.
// Memory is bounded by max_keys pending events: past that the stream is hopelessly behind
// and push() says so (the gateway then closes the stream; the client reconnects and lists
// again, see docs/server.md).
#pragma once

#include <cstddef>
#include <deque>
#include <map>
#include <optional>
#include <string>

namespace basintwin::server {

class EventQueue {
 public:
  explicit EventQueue(std::size_t max_keys) : max_keys_(max_keys) {}

  // Queues `text` under `key`, replacing a pending event of the same key. False (and
  // nothing queued) when that would make more than max_keys keys pending.
  bool push(const std::string& key, std::string text);
  // The oldest pending event, removed; nullopt when none is pending.
  std::optional<std::string> pop();

  std::size_t pending() const { return order_.size(); }
  // Events replaced by a newer one of the same key before they were sent.
  std::size_t coalesced() const { return coalesced_; }

 private:
  std::size_t max_keys_;
  std::deque<std::string> order_;             // keys, oldest first
  std::map<std::string, std::string> texts_;  // pending text per key
  std::size_t coalesced_ = 0;
};

}  // namespace basintwin::server
