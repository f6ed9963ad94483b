#include "server/http/event_queue.hpp"

namespace basintwin::server {

bool EventQueue::push(const std::string& key, std::string text) {
  const auto it = texts_.find(key);
  if (it != texts_.end()) {
    it->second = std::move(text);
    ++coalesced_;
    return true;
  }
  if (order_.size() >= max_keys_) return false;
  order_.push_back(key);
  texts_.emplace(key, std::move(text));
  return true;
}

std::optional<std::string> EventQueue::pop() {
  if (order_.empty()) return std::nullopt;
  const auto it = texts_.find(order_.front());
  order_.pop_front();
  std::string text = std::move(it->second);
  texts_.erase(it);
  return text;
}

}  // namespace basintwin::server
