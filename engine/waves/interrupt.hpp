// Abandoning long wave-field work: the pair table, the spurious free waves, the per-point
// pair sums and the series loops poll an interrupt hook every few milliseconds of work. A
// run installs its hook for the thread it runs on (sim::RunControl::cancelled, throwing
// sim::RunCancelled), so that a cancel stops it in setup as well as in its time loop. Without
// a hook polling costs one thread-local load.
#pragma once

#include <functional>

namespace basintwin::waves {

// Installs `hook` for the calling thread for the scope's lifetime (scopes nest: the inner
// one is polled until it ends). The hook may throw; the exception leaves the polling loop and
// every wave-field call above it.
class InterruptScope {
 public:
  explicit InterruptScope(std::function<void()> hook);
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;

 private:
  std::function<void()> hook_;
  const std::function<void()>* previous_;
};

// Calls the calling thread's hook, if any.
void poll_interrupt();

}  // namespace basintwin::waves
