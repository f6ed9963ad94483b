// The SSE stream's queue: one pending event per key, newest text in the oldest key's place,
// and a hard bound on the keys pending.
#include "server/http/event_queue.hpp"

#include <gtest/gtest.h>

namespace basintwin::server {
namespace {

TEST(EventQueue, DeliversInOrderWhenTheClientKeepsUp) {
  EventQueue queue(8);
  ASSERT_TRUE(queue.push("run:1", "a"));
  EXPECT_EQ(queue.pop(), "a");
  ASSERT_TRUE(queue.push("run:1", "b"));
  ASSERT_TRUE(queue.push("batch:1", "c"));
  EXPECT_EQ(queue.pop(), "b");
  EXPECT_EQ(queue.pop(), "c");
  EXPECT_EQ(queue.pop(), std::nullopt);
  EXPECT_EQ(queue.coalesced(), 0u);
}

TEST(EventQueue, ASlowClientGetsTheLatestEventPerKeyInFirstPendingOrder) {
  EventQueue queue(8);
  ASSERT_TRUE(queue.push("run:1", "run 1 at 10 %"));
  ASSERT_TRUE(queue.push("run:2", "run 2 QUEUED"));
  for (int percent = 20; percent <= 100; percent += 10) {
    ASSERT_TRUE(queue.push("run:1", "run 1 at " + std::to_string(percent) + " %"));
  }
  ASSERT_TRUE(queue.push("batch:1", "batch 1 RUNNING"));
  EXPECT_EQ(queue.pending(), 3u);
  EXPECT_EQ(queue.coalesced(), 9u);
  EXPECT_EQ(queue.pop(), "run 1 at 100 %");
  EXPECT_EQ(queue.pop(), "run 2 QUEUED");
  EXPECT_EQ(queue.pop(), "batch 1 RUNNING");
  EXPECT_EQ(queue.pop(), std::nullopt);
}

TEST(EventQueue, RefusesAKeyBeyondTheBoundButStillCoalescesPendingOnes) {
  EventQueue queue(2);
  ASSERT_TRUE(queue.push("run:1", "a"));
  ASSERT_TRUE(queue.push("run:2", "b"));
  EXPECT_FALSE(queue.push("run:3", "c"));
  EXPECT_TRUE(queue.push("run:2", "b2"));
  EXPECT_EQ(queue.pending(), 2u);
  EXPECT_EQ(queue.pop(), "a");
  EXPECT_TRUE(queue.push("run:3", "c"));  // room again
  EXPECT_EQ(queue.pop(), "b2");
  EXPECT_EQ(queue.pop(), "c");
}

}  // namespace
}  // namespace basintwin::server
