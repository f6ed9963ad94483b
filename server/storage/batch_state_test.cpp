// The batch state rule, case by case. Source: the rule as docs/server.md states it ("a
// batch's state follows its members"): QUEUED until a member starts or ends, RUNNING while
// members are active or missing or a decomposition is pending, then FAILED over CANCELLED
// over SUCCEEDED.
#include <gtest/gtest.h>

#include "server/storage/batch_state.hpp"

namespace bs = basintwin::server;
using bs::RunState;

namespace {

bs::BatchCounts pair(std::int64_t groups = 1) {
  bs::BatchCounts c;
  c.kind = bs::BatchKind::kPair;
  c.groups = groups;
  c.expected_runs = 2 * groups;
  return c;
}

}  // namespace

TEST(BatchState, QueuedUntilAMemberStartsOrEnds) {
  auto c = pair();
  c[RunState::kQueued] = 2;
  EXPECT_EQ(bs::batch_state(c), RunState::kQueued);
  c[RunState::kQueued] = 1;
  c[RunState::kRunning] = 1;
  EXPECT_EQ(bs::batch_state(c), RunState::kRunning);
  c[RunState::kRunning] = 0;
  c[RunState::kSucceeded] = 1;
  EXPECT_EQ(bs::batch_state(c), RunState::kRunning);  // one ended, one still queued
}

TEST(BatchState, AMissingUploadKeepsTheBatchRunning) {
  auto c = pair();
  c[RunState::kSucceeded] = 1;  // the crest uploaded, the trough still to come
  EXPECT_EQ(bs::batch_state(c), RunState::kRunning);
  c[RunState::kSucceeded] = 0;
  EXPECT_EQ(bs::batch_state(c), RunState::kQueued);  // nothing uploaded yet
}

TEST(BatchState, APairIsRunningUntilEveryGroupIsDecomposed) {
  auto c = pair(2);
  c[RunState::kSucceeded] = 4;
  EXPECT_EQ(bs::batch_state(c), RunState::kRunning);
  c.decompositions_succeeded = 1;
  EXPECT_EQ(bs::batch_state(c), RunState::kRunning);
  c.decompositions_succeeded = 2;
  EXPECT_EQ(bs::batch_state(c), RunState::kSucceeded);
}

TEST(BatchState, ASingleRunNeedsNoDecomposition) {
  bs::BatchCounts c;
  c.kind = bs::BatchKind::kSingle;
  c.groups = 1;
  c.expected_runs = 1;
  c[RunState::kSucceeded] = 1;
  EXPECT_EQ(bs::batch_state(c), RunState::kSucceeded);
}

TEST(BatchState, FailedWinsOverCancelledWhichWinsOverSucceeded) {
  auto c = pair(2);
  c[RunState::kSucceeded] = 2;
  c[RunState::kCancelled] = 1;
  c[RunState::kFailed] = 1;
  EXPECT_EQ(bs::batch_state(c), RunState::kFailed);
  c[RunState::kFailed] = 0;
  c[RunState::kSucceeded] = 3;
  EXPECT_EQ(bs::batch_state(c), RunState::kCancelled);
  c[RunState::kCancelled] = 0;
  c[RunState::kSucceeded] = 4;
  c.decompositions_succeeded = 1;
  c.decompositions_failed = 1;
  EXPECT_EQ(bs::batch_state(c), RunState::kFailed);  // a failed analysis fails the batch
}
