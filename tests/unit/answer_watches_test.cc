#include "services/controller/answer_watches.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <stdexcept>

namespace {

using quad::controller::AnswerWatches;
using quad::controller::kStateWriterSlots;

constexpr int64_t kMs = 1'000'000;
constexpr int64_t kDeadline = 5 * kMs;

// GIVEN a plant in slot 0 answered every 1 ms WHEN a foreign writer in slot 1 interleaves states
// whose seq keeps going back THEN the plant's watch is neither restarted nor filled: no miss.
TEST(AnswerWatches, ForeignRegressionsLeaveThePlantsWatch) {
  AnswerWatches w(kDeadline);
  for (uint64_t seq = 1; seq <= 100; ++seq) {
    const int64_t t = static_cast<int64_t>(seq) * kMs;
    w.stateArrived(0, false);
    EXPECT_EQ(w.answered(0, seq, false, t).missed, 0u);
    w.stateArrived(1, false);
    w.answered(1, 1000 - seq, false, t + kMs / 2);  // always lower: a regression each time
  }
  EXPECT_EQ(w.misses(), 0u);
  EXPECT_LE(w.maxGapNs(), kMs);
}

// GIVEN a plant in slot 0 WHEN it pauses 12 ms at a 5 ms deadline while another writer keeps
// being answered THEN the plant's watch counts the 2 missed deadlines (the other writer's answers
// do not hide the gap).
TEST(AnswerWatches, AnotherWritersAnswersDoNotHideAGap) {
  AnswerWatches w(kDeadline);
  w.answered(0, 1, false, 0);
  for (int k = 1; k <= 12; ++k) w.answered(1, static_cast<uint64_t>(k), false, k * kMs);
  EXPECT_EQ(w.answered(0, 2, false, 12 * kMs).missed, 2u);
  EXPECT_EQ(w.misses(), 2u);
  EXPECT_EQ(w.maxGapNs(), 12 * kMs);
}

// GIVEN one writer WHEN its seq goes back (a new run), or it answers state 0, or after its final
// state THEN the silence before the next answer is no miss.
TEST(AnswerWatches, ANewRunStartsANewWatchOfItsSlot) {
  AnswerWatches w(kDeadline);
  w.answered(2, 1, false, 0);
  w.answered(2, 2, false, kMs);
  EXPECT_EQ(w.answered(2, 1, false, 100 * kMs).missed, 0u);  // back to 1: a new run
  w.answered(2, 2, true, 101 * kMs);                         // final
  EXPECT_EQ(w.answered(2, 3, false, 200 * kMs).missed, 0u);
  EXPECT_EQ(w.answered(2, 0, false, 300 * kMs).missed, 0u);  // state 0: no loop yet
  EXPECT_EQ(w.answered(2, 1, false, 400 * kMs).missed, 0u);
  EXPECT_EQ(w.answered(2, 2, false, 411 * kMs).missed, 2u);  // but a real gap still counts
  EXPECT_EQ(w.misses(), 2u);
}

// GIVEN two writers flying WHEN one sends its final state THEN the other is still flying; when
// both have ended (or lost their slot) nobody is.
TEST(AnswerWatches, FlyingUntilEveryWriterHasEnded) {
  AnswerWatches w(kDeadline);
  EXPECT_FALSE(w.flying());
  w.stateArrived(0, false);
  w.stateArrived(kStateWriterSlots - 1, false);
  w.stateArrived(0, true);
  EXPECT_TRUE(w.flying());
  w.forget(kStateWriterSlots - 1);
  EXPECT_FALSE(w.flying());
  w.stateArrived(kStateWriterSlots + 5, false);  // beyond the table: the overflow slot
  EXPECT_TRUE(w.flying());
  w.stateArrived(kStateWriterSlots - 1, true);
  EXPECT_FALSE(w.flying());
}

// GIVEN a slot WHEN it is given to a new writer THEN its old watch does not measure a gap to the
// new writer's first answer.
TEST(AnswerWatches, ForgetStartsTheSlotAfresh) {
  AnswerWatches w(kDeadline);
  w.answered(3, 10, false, 0);
  w.forget(3);
  EXPECT_EQ(w.answered(3, 11, false, 50 * kMs).missed, 0u);
  EXPECT_EQ(w.misses(), 0u);
}

TEST(AnswerWatches, RefusesANonPositiveDeadline) {
  EXPECT_THROW(AnswerWatches(0), std::invalid_argument);
}

}  // namespace
