// InputHold on its own: which input each cycle gets (the on-time answer, the held one, the
// failsafe), the failsafe state machine, its events and counts.
#include "services/plant/input_hold.h"

#include <gtest/gtest.h>

#include "services/contract/codes.h"

namespace quad::plant {
namespace {

const model::Input kHover(4.905, 0.0, 0.0, 0.0);

Answer answer(uint64_t seq, double u1) {
  Answer a;
  a.valid = true;
  a.seq = seq;
  a.u = model::Input(u1, 0.1, -0.1, 0.01);
  a.controller = contract::kLawModified;
  return a;
}

TEST(InputHold, BeforeAnyAnswerTheInputIsTheFailsafeInputWithoutTheFailsafeFlag) {
  // GIVEN a hold that has closed no cycle
  const InputHold hold(kHover, 3, false);
  // WHEN a cycle's input is chosen without an answer
  const CycleInput in = hold.input({});
  // THEN it is hover thrust, answering nothing, and not marked as failsafe
  EXPECT_EQ(in.u, kHover);
  EXPECT_EQ(in.answered_seq, -1);
  EXPECT_EQ(in.controller, kNoController);
  EXPECT_FALSE(in.failsafe);
  EXPECT_FALSE(hold.held().valid);
}

TEST(InputHold, ACycleClosedWithItsAnswerTakesThatAnswerAndHoldsIt) {
  // GIVEN a hold
  InputHold hold(kHover, 3, false);
  // WHEN cycle 0 closes with its answer
  const StepEvents ev = hold.close(0, answer(0, 6.0));
  // THEN the step is on time and the answer is held and chosen
  EXPECT_EQ(ev.seq, 0u);
  EXPECT_TRUE(ev.on_time);
  EXPECT_EQ(ev.missing_run, 0u);
  EXPECT_EQ(ev.held_answered_seq, 0);
  const CycleInput in = hold.input({});
  EXPECT_EQ(in.u, answer(0, 6.0).u);
  EXPECT_EQ(in.answered_seq, 0);
  EXPECT_EQ(in.controller, contract::kLawModified);
  EXPECT_FALSE(in.failsafe);
  EXPECT_EQ(hold.counts().on_time, 1u);
}

TEST(InputHold, ALateAnswerClosesACycleAsFreshAndEndsTheFailsafe) {
  // GIVEN failsafe after 2 missing cycles, entered at cycle 2
  InputHold hold(kHover, 2, false);
  hold.close(0, answer(0, 6.0));
  hold.close(1, {});
  ASSERT_TRUE(hold.close(2, {}).failsafe_entered);
  // WHEN cycle 3 closes with a late answer to state 1
  const StepEvents ev = hold.close(3, answer(1, 7.0), /*late=*/true);
  // THEN it is applied late (not on time), held, and it ends the failsafe
  EXPECT_TRUE(ev.applied_late);
  EXPECT_FALSE(ev.on_time);
  EXPECT_TRUE(ev.failsafe_left);
  EXPECT_EQ(ev.missing_run, 0u);
  EXPECT_EQ(hold.held().seq, 1u);
  EXPECT_EQ(hold.input({}).answered_seq, 1);
  EXPECT_EQ(hold.input({}).u(0), 7.0);
  EXPECT_EQ(hold.counts().applied_late, 1u);
  EXPECT_EQ(hold.counts().on_time, 1u);
  EXPECT_EQ(hold.counts().missing, 2u);
}

TEST(InputHold, ACycleWithoutAnAnswerKeepsTheHeldInput) {
  // GIVEN cycle 0 closed with its answer
  InputHold hold(kHover, 3, false);
  hold.close(0, answer(0, 6.0));
  // WHEN cycles 1 and 2 close without one
  hold.close(1, {});
  const StepEvents ev = hold.close(2, {});
  // THEN the answer to 0 is still the input, and the missing cycles are counted in a run
  EXPECT_FALSE(ev.on_time);
  EXPECT_EQ(ev.missing_run, 2u);
  EXPECT_EQ(ev.held_answered_seq, 0);
  EXPECT_FALSE(ev.failsafe_entered);
  EXPECT_EQ(hold.input({}).u, answer(0, 6.0).u);
  EXPECT_EQ(hold.input({}).answered_seq, 0);
  EXPECT_EQ(hold.counts().missing, 2u);
}

TEST(InputHold, AfterKMissingCyclesTheFailsafeStartsAndTheNextOnTimeAnswerEndsIt) {
  // GIVEN failsafe after 2 missing cycles, and cycle 0 answered
  InputHold hold(kHover, 2, false);
  hold.close(0, answer(0, 6.0));
  // WHEN cycles 1, 2 and 3 close without an answer
  EXPECT_FALSE(hold.close(1, {}).failsafe_entered);
  const StepEvents entered = hold.close(2, {});
  hold.close(3, {});
  // THEN the failsafe starts at the second missing cycle, with hover thrust
  EXPECT_TRUE(entered.failsafe_entered);
  EXPECT_EQ(entered.seq, 2u);
  EXPECT_TRUE(hold.failsafe());
  const CycleInput in = hold.input({});
  EXPECT_EQ(in.u, kHover);
  EXPECT_TRUE(in.failsafe);
  EXPECT_EQ(in.answered_seq, -1);
  EXPECT_EQ(in.controller, kNoController);
  EXPECT_EQ(hold.held().seq, 0u);  // the last answer is still known
  // WHEN cycle 4 closes with its answer
  const StepEvents left = hold.close(4, answer(4, 7.0));
  // THEN the failsafe ends, reporting its two cycles, and the new answer is the input
  EXPECT_TRUE(left.failsafe_left);
  EXPECT_EQ(left.failsafe_run, 2u);
  EXPECT_FALSE(hold.failsafe());
  EXPECT_EQ(hold.input({}).u(0), 7.0);
  const InputHold::Counts& c = hold.counts();
  EXPECT_EQ(c.failsafe_entries, 1u);
  EXPECT_EQ(c.failsafe_exits, 1u);
  EXPECT_EQ(c.failsafe_cycles, 2u);
  EXPECT_EQ(c.missing, 3u);
  EXPECT_EQ(c.on_time, 2u);
}

TEST(InputHold, AFailsafeRunRestartsItsCountAtTheNextEntry) {
  // GIVEN failsafe after 1 missing cycle: one failsafe cycle, then an answer
  InputHold hold(kHover, 1, false);
  hold.close(0, {});
  hold.close(1, answer(1, 6.0));
  // WHEN the failsafe comes back for three cycles and ends
  hold.close(2, {});
  hold.close(3, {});
  hold.close(4, {});
  const StepEvents left = hold.close(5, answer(5, 6.0));
  // THEN the run reported is the second one only
  EXPECT_EQ(left.failsafe_run, 3u);
  EXPECT_EQ(hold.counts().failsafe_entries, 2u);
  EXPECT_EQ(hold.counts().failsafe_cycles, 4u);
}

TEST(InputHold, InLockstepTheFailsafeNeverStarts) {
  // GIVEN a lockstep hold with failsafe after 1 period
  InputHold hold(kHover, 1, true);
  hold.close(0, answer(0, 6.0));
  // WHEN many cycles close without an answer
  for (uint64_t n = 1; n <= 50; ++n) EXPECT_FALSE(hold.close(n, {}).failsafe_entered);
  // THEN the held input stays
  EXPECT_FALSE(hold.failsafe());
  EXPECT_EQ(hold.input({}).answered_seq, 0);
  EXPECT_EQ(hold.counts().failsafe_cycles, 0u);
}

TEST(InputHold, AnAnswerGivenForTheCycleIsItsInputOverHeldAndFailsafe) {
  // GIVEN a hold in the failsafe
  InputHold hold(kHover, 1, false);
  hold.close(0, {});
  ASSERT_TRUE(hold.failsafe());
  // WHEN the final state's answer is taken without a step
  hold.acceptFinal();
  const CycleInput in = hold.input(answer(1, 8.0));
  // THEN it is the row's input, counted on time, and the hold's state is untouched
  EXPECT_EQ(in.u(0), 8.0);
  EXPECT_EQ(in.answered_seq, 1);
  EXPECT_FALSE(in.failsafe);
  EXPECT_EQ(hold.counts().on_time, 1u);
  EXPECT_TRUE(hold.failsafe());
  EXPECT_FALSE(hold.held().valid);
}

}  // namespace
}  // namespace quad::plant
