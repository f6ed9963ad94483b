#include "engine/waves/interrupt.hpp"

namespace basintwin::waves {
namespace {

thread_local const std::function<void()>* current_hook = nullptr;

}  // namespace

InterruptScope::InterruptScope(std::function<void()> hook)
    : hook_(std::move(hook)), previous_(current_hook) {
  current_hook = hook_ ? &hook_ : previous_;
}

InterruptScope::~InterruptScope() { current_hook = previous_; }

void poll_interrupt() {
  if (current_hook != nullptr) (*current_hook)();
}

}  // namespace basintwin::waves
