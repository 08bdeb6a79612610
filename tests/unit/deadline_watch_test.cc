// DeadlineWatch on its own: the state deadline on the plant's clock, the split of the misses by
// what took the loop thread's time, and Fast DDS's count kept only while the run lasts.
#include "services/plant/deadline_watch.h"

#include <gtest/gtest.h>

namespace quad::plant {
namespace {

constexpr int64_t kDeadline = 5'000'000;  // [ns]

TEST(DeadlineWatch, CountsTheDeadlinesMissedBetweenTwoPublishedStates) {
  // GIVEN a 5 ms deadline
  DeadlineWatch watch(kDeadline);
  // WHEN states are published 4 ms, then 16 ms apart
  watch.statePublished(0, -1, 0);
  watch.statePublished(4'000'000, -1, 0);
  watch.statePublished(20'000'000, -1, 0);
  // THEN the 16 ms gap missed three deadlines and is the longest
  const DeadlineWatch::Counts c = watch.counts();
  EXPECT_EQ(c.misses, 3u);
  EXPECT_EQ(c.gap_max_ns, 16'000'000);
  EXPECT_EQ(c.queued + c.timer_late, 0u);  // the waits were unknown
}

TEST(DeadlineWatch, AGapSpentMostlyOnTheRunQueueIsQueued) {
  // GIVEN a published state after 1 ms of run-queue wait in total
  DeadlineWatch watch(kDeadline);
  watch.statePublished(0, 1'000'000, 0);
  // WHEN the next comes 10 ms later, with 5 ms more run-queue wait (half the gap)
  watch.statePublished(10'000'000, 6'000'000, 6'000'000);
  // THEN its misses are queued, not timer late
  EXPECT_EQ(watch.counts().misses, 1u);
  EXPECT_EQ(watch.counts().queued, 1u);
  EXPECT_EQ(watch.counts().timer_late, 0u);
}

TEST(DeadlineWatch, AWakeUpLateBeyondTheRunQueueWaitIsTimerLate) {
  // GIVEN a published state
  DeadlineWatch watch(kDeadline);
  watch.statePublished(0, 0, 0);
  // WHEN the next comes 8 ms later, after 1 ms on the run queue and a wake-up 5 ms late
  watch.statePublished(8'000'000, 1'000'000, 5'000'000);
  // THEN the 4 ms of lateness beyond the wait is half the gap: timer late
  EXPECT_EQ(watch.counts().timer_late, 1u);
  // AND a gap where neither took half of it is in no part of the split
  watch.statePublished(16'000'000, 2'000'000, 3'000'000);
  const DeadlineWatch::Counts c = watch.counts();
  EXPECT_EQ(c.misses, 2u);
  EXPECT_EQ(c.timer_late, 1u);
  EXPECT_EQ(c.queued, 0u);
}

TEST(DeadlineWatch, AnUnknownRunQueueWaitClassifiesNeitherItsGapNorTheNext) {
  // GIVEN a published state with a known wait, then one 10 ms later with an unknown wait
  DeadlineWatch watch(kDeadline);
  watch.statePublished(0, 0, 0);
  watch.statePublished(10'000'000, -1, 9'000'000);
  // WHEN the next comes 10 ms later with a known wait
  watch.statePublished(20'000'000, 9'000'000, 0);
  // THEN both gaps' misses count, and none is split (no wait to compare with)
  const DeadlineWatch::Counts c = watch.counts();
  EXPECT_EQ(c.misses, 2u);
  EXPECT_EQ(c.queued, 0u);
  EXPECT_EQ(c.timer_late, 0u);
}

TEST(DeadlineWatch, FastDdsMissesCountOnlyWhileTheRunLasts) {
  // GIVEN a watch that is not counting yet
  DeadlineWatch watch(kDeadline);
  // WHEN Fast DDS reports misses before, during and after the run
  watch.addDdsMisses(4);
  watch.setCounting(true);
  watch.addDdsMisses(2);
  watch.addDdsMisses(1);
  watch.setCounting(false);
  watch.addDdsMisses(8);
  // THEN only those during the run are kept
  EXPECT_EQ(watch.counts().dds_misses, 3u);
}

TEST(DeadlineWatch, WithoutADeadlineOnlyTheFastDdsCountIsKept) {
  // GIVEN no deadline (lockstep)
  DeadlineWatch watch(0);
  watch.setCounting(true);
  // WHEN states are published a second apart and Fast DDS reports a miss
  watch.statePublished(0, 0, 0);
  watch.statePublished(1'000'000'000, 900'000'000, 0);
  watch.addDdsMisses(1);
  // THEN no miss or gap is counted, but the Fast DDS count is
  const DeadlineWatch::Counts c = watch.counts();
  EXPECT_EQ(c.misses, 0u);
  EXPECT_EQ(c.gap_max_ns, 0);
  EXPECT_EQ(c.queued, 0u);
  EXPECT_EQ(c.dds_misses, 1u);
}

}  // namespace
}  // namespace quad::plant
