// Waiting on a state in tests: poll a condition every 2 ms until it holds or a limit passes.
// Tests wait on states, never on wall time; the limit only bounds a test that would otherwise
// hang, so it is generous for a loaded two-core machine.
#pragma once

#include <chrono>
#include <functional>

namespace basintwin::testing {

inline constexpr std::chrono::milliseconds kDefaultWaitLimit{30'000};

// True once the condition held; false when the limit passed first.
bool wait_until(const std::function<bool()>& condition,
                std::chrono::milliseconds limit = kDefaultWaitLimit);

}  // namespace basintwin::testing
