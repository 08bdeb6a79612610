// DeadlineCounter: one miss per full deadline elapsed between two publications, none at or
// under the deadline, no gap across reset(), the longest gap, and a refused period.
#include "services/runtime/deadline_counter.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <stdexcept>
#include <thread>

namespace quad::services {
namespace {

constexpr int64_t kMs = 1'000'000;

TEST(DeadlineCounter, CountsOneMissPerFullDeadlineElapsed) {
  DeadlineCounter d(5 * kMs);
  d.published(0);  // starts the watch: nothing to count yet
  EXPECT_EQ(d.misses(), 0u);
  EXPECT_EQ(d.maxGapNs(), 0);
  d.published(5 * kMs);  // exactly the deadline: met
  EXPECT_EQ(d.misses(), 0u);
  d.published(5 * kMs + 5 * kMs + 1);  // 1 ns late: one deadline passed without a sample
  EXPECT_EQ(d.misses(), 1u);
  const int64_t t = 10 * kMs + 1;
  d.published(t + 12 * kMs);  // deadlines at +5 and +10 passed, the one at +15 not yet
  EXPECT_EQ(d.misses(), 3u);
  d.published(t + 12 * kMs + 10 * kMs);  // deadline at +5 passed, +10 met by this sample
  EXPECT_EQ(d.misses(), 4u);
  EXPECT_EQ(d.maxGapNs(), 12 * kMs);
  EXPECT_EQ(d.periodNs(), 5 * kMs);
}

// The 1 kHz loop of this system: 4.9 ms gaps are no miss at a 5 ms deadline (Fast DDS 2.9
// counts them: its timer is re-armed with the time left rounded down to 4 ms).
TEST(DeadlineCounter, GapsUnderTheDeadlineAreNoMiss) {
  DeadlineCounter d(5 * kMs);
  int64_t t = 0;
  for (int i = 0; i < 1000; ++i) {
    d.published(t);
    t += (i % 100 == 99) ? 4'900'000 : kMs;
  }
  EXPECT_EQ(d.misses(), 0u);
  EXPECT_EQ(d.maxGapNs(), 4'900'000);
}

TEST(DeadlineCounter, ResetEndsTheWatchAndKeepsTheCounts) {
  DeadlineCounter d(5 * kMs);
  d.published(0);
  d.published(11 * kMs);  // 2 misses
  d.reset();
  d.published(1000 * kMs);  // a new run 989 ms later: no miss
  EXPECT_EQ(d.misses(), 2u);
  d.published(1004 * kMs);
  EXPECT_EQ(d.misses(), 2u);
  EXPECT_EQ(d.maxGapNs(), 11 * kMs);
}

TEST(DeadlineCounter, ATimeBeforeThePreviousOneCountsNoGapAndMovesNothingBack) {
  DeadlineCounter d(5 * kMs);
  d.published(100 * kMs);
  d.published(50 * kMs);
  EXPECT_EQ(d.misses(), 0u);
  EXPECT_EQ(d.maxGapNs(), 0);
  d.published(101 * kMs);  // 1 ms after the newest time, not 51 ms after the earlier one
  EXPECT_EQ(d.misses(), 0u);
  EXPECT_EQ(d.maxGapNs(), kMs);
}

TEST(DeadlineCounter, RefusesANonPositiveDeadline) {
  EXPECT_THROW(DeadlineCounter(0), std::invalid_argument);
  EXPECT_THROW(DeadlineCounter(-5), std::invalid_argument);
}

// The writer's thread publishes while another reads (the plant's report thread, the
// controller's supervisor): the reader sees counts that only grow, up to the final ones.
TEST(DeadlineCounter, ReadersOnOtherThreadsSeeGrowingCounts) {
  DeadlineCounter d(kMs);
  std::atomic<bool> reading{false}, done{false};
  std::thread writer([&] {
    while (!reading) std::this_thread::yield();
    for (int64_t i = 0; i <= 20000; ++i) d.published(i * 3 * kMs);  // each gap: 2 misses
    done = true;
  });
  uint64_t last = 0;
  bool grew_monotonically = true;
  reading = true;
  while (!done) {
    const uint64_t m = d.misses();
    grew_monotonically = grew_monotonically && m >= last;
    last = m;
  }
  writer.join();
  EXPECT_TRUE(grew_monotonically);
  EXPECT_EQ(d.misses(), 40000u);
  EXPECT_EQ(d.maxGapNs(), 3 * kMs);
}

}  // namespace
}  // namespace quad::services
