#include "services/controller/state_writers.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <stdexcept>

namespace {

using quad::controller::kMaxStateWriters;
using quad::controller::kWriterIdleNs;
using quad::controller::StateWriters;
using quad::controller::WriterKey;

WriterKey key(uint8_t n) {
  WriterKey k{};
  k[0] = n;
  k[15] = 3;
  return k;
}

constexpr int64_t kMs = 1'000'000;

// GIVEN two writers WHEN each sends states THEN each keeps its own slot, first seen fresh.
TEST(StateWriters, GivesEachWriterItsOwnSlot) {
  StateWriters w(4000.0, 10.0);
  const auto a = w.onState(key(1), 0);
  const auto b = w.onState(key(2), 0);
  EXPECT_TRUE(a.fresh);
  EXPECT_TRUE(b.fresh);
  EXPECT_NE(a.slot, b.slot);
  const auto a2 = w.onState(key(1), kMs);
  EXPECT_FALSE(a2.fresh);
  EXPECT_EQ(a2.slot, a.slot);
  EXPECT_EQ(w.writersSeen(), 2u);
}

// GIVEN a writer flooding WHEN it exceeds its rate THEN the excess is not admitted and counted,
// and another writer at its own rate is untouched.
TEST(StateWriters, DropsAFloodingWritersExcessOnly) {
  StateWriters w(4000.0, 10.0);  // 4 states per ms, 10 at once
  int flood_admitted = 0, plant_admitted = 0;
  for (int64_t t = 0; t < 100 * kMs; t += kMs / 20) {  // flood at 20 kHz for 100 ms
    flood_admitted += w.onState(key(9), t).admitted;
    if (t % kMs == 0) plant_admitted += w.onState(key(1), t).admitted;  // plant at 1 kHz
  }
  EXPECT_EQ(plant_admitted, 100);
  EXPECT_LE(flood_admitted, 4 * 100 + 10);
  EXPECT_GE(flood_admitted, 4 * 100 - 10);
  EXPECT_EQ(w.dropped(), 2000u - static_cast<uint64_t>(flood_admitted));
}

// GIVEN a full table WHEN a new writer arrives THEN it takes an idle writer's slot, else it is
// counted and shares the overflow slot; writers with slots keep them.
TEST(StateWriters, ReusesIdleSlotsAndCountsOverflow) {
  StateWriters w(4000.0, 10.0);
  for (uint8_t i = 0; i < kMaxStateWriters; ++i) {
    EXPECT_LT(w.onState(key(i), 0).slot, kMaxStateWriters);
  }
  const auto over = w.onState(key(100), kMs);
  EXPECT_EQ(over.slot, kMaxStateWriters);
  EXPECT_EQ(w.overflows(), 1u);
  // All but writer 0 keep talking; after the idle time writer 0's slot goes to the newcomer.
  for (uint8_t i = 1; i < kMaxStateWriters; ++i) w.onState(key(i), kWriterIdleNs);
  const auto newcomer = w.onState(key(101), kWriterIdleNs);
  EXPECT_EQ(newcomer.slot, 0u);
  EXPECT_TRUE(newcomer.fresh);
  EXPECT_EQ(w.writersSeen(), kMaxStateWriters + 1);
  EXPECT_EQ(w.onState(key(0), kWriterIdleNs).slot, kMaxStateWriters);  // it lost its slot
  EXPECT_EQ(w.overflows(), 2u);
}

TEST(StateWriters, RefusesABadRateOrBurst) {
  EXPECT_THROW(StateWriters(0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(StateWriters(1000.0, 0.5), std::invalid_argument);
}

}  // namespace
