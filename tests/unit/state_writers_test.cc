#include "services/controller/state_writers.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <stdexcept>

namespace {

using quad::controller::kDemotionNs;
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
  StateWriters w(4000.0, 10.0, 100.0);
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
  StateWriters w(4000.0, 10.0, 100.0);  // 4 states per ms, 10 at once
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
  StateWriters w(4000.0, 10.0, 100.0);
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
  EXPECT_THROW(StateWriters(0.0, 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(StateWriters(1000.0, 0.5, 1.0), std::invalid_argument);
  EXPECT_THROW(StateWriters(1000.0, 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(StateWriters(1000.0, 1.0, 2000.0), std::invalid_argument);
}

// GIVEN a writer admitted at 4 states per ms WHEN it is demoted (a seq anomaly) THEN for the
// next second it is admitted at the demoted rate (100/s, one token at most), another writer is
// untouched, and after kDemotionNs its full rate returns; a demotion within one counts once.
TEST(StateWriters, ADemotedWriterIsAdmittedAtTheDemotedRateForASecond) {
  StateWriters w(4000.0, 10.0, 100.0);
  const auto a = w.onState(key(1), 0);
  ASSERT_TRUE(a.admitted);
  w.demote(a.slot, 0);
  w.demote(a.slot, kMs);  // extends, not a new demotion
  EXPECT_EQ(w.demotions(), 1u);
  int admitted = 0;
  for (int64_t t = 1; t <= 500; ++t) admitted += w.onState(key(1), t * kMs).admitted ? 1 : 0;
  EXPECT_GE(admitted, 49);  // 100/s over 0.5 s, the one token left at the demotion included
  EXPECT_LE(admitted, 51);
  int other = 0;
  for (int64_t t = 1; t <= 10; ++t) other += w.onState(key(2), 500 * kMs + t).admitted ? 1 : 0;
  EXPECT_EQ(other, 10);  // its own full bucket
  admitted = 0;
  for (int64_t k = 0; k < 40; ++k) {
    admitted += w.onState(key(1), kMs + kDemotionNs + k * kMs / 4).admitted ? 1 : 0;
  }
  EXPECT_GE(admitted, 39);  // 4 per ms again
}

}  // namespace
