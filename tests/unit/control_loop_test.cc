// ControlLoop: the controller service's control path and hot swap, without DDS. The swap must
// take effect exactly at the next step, never skip a step or let the old law answer after the
// switch, answer the first state after it exactly as a fresh law would, and leave the running
// law untouched when a request is refused.
#include "services/controller/control_loop.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <thread>
#include <vector>

#include "common/control/sdre.h"
#include "common/model/quadrotor.h"
#include "services/contract/codes.h"

namespace quad::controller {
namespace {

using control::ControllerKind;
using ::testing::HasSubstr;

WeightDiagonals diagonals(double q, double r) {
  WeightDiagonals w;
  w.first.fill(q);
  w.second.fill(r);
  return w;
}

control::SdreWeights weights(const WeightDiagonals& w) {
  control::SdreWeights s;
  for (int i = 0; i < 6; ++i) s.q(i, i) = w.first[i];
  for (int i = 0; i < 3; ++i) s.r(i, i) = w.second[i];
  return s;
}

// A closed loop around the ControlLoop, as the service runs it: state n in, control n out,
// plant stepped with it.
class Flight {
 public:
  explicit Flight(ControlLoop* loop)
      : loop_(loop), plant_(model::QuadrotorParams{}, model::ActuatorModel::kIdeal) {}

  /// Steps the loop on the current state; returns the result and advances the plant.
  StepResult step() {
    StepResult r;
    EXPECT_TRUE(loop_->step(seq_, x_, &r)) << "seq " << seq_ << ": " << r.error;
    last_x_ = x_;
    x_ = plant_.step(x_, plant_.actuate(r.u), 1e-3);
    ++seq_;
    return r;
  }
  const model::State& lastState() const { return last_x_; }
  const model::State& state() const { return x_; }
  uint64_t seq() const { return seq_; }

 private:
  ControlLoop* loop_;
  model::Quadrotor plant_;
  model::State x_ = model::paperInitialState();
  model::State last_x_ = model::State::Zero();
  uint64_t seq_ = 0;
};

ControlLoop makeLoop(ControllerKind initial, const WeightDiagonals& w = diagonals(1, 1)) {
  return ControlLoop(model::QuadrotorParams{}, control::AltitudeConfig{}, initial, w);
}

void expectSameControl(const model::Input& a, const model::Input& b) {
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(a(i), b(i), 1e-12 * (1.0 + std::abs(b(i)))) << i;
}

TEST(ControlLoop, TheInitialLawIsActiveFromTheFirstStateStepped) {
  ControlLoop loop = makeLoop(ControllerKind::kModified);
  ControlLoopStatus s = loop.status();
  EXPECT_EQ(s.active, ControllerKind::kModified);
  EXPECT_FALSE(s.active_since_valid);
  EXPECT_EQ(s.generation, 0u);
  EXPECT_EQ(s.applied_request_id, 0u);

  StepResult r;
  ASSERT_TRUE(loop.step(7, model::paperInitialState(), &r));
  EXPECT_EQ(r.kind, ControllerKind::kModified);
  EXPECT_FALSE(r.switched);
  s = loop.status();
  EXPECT_TRUE(s.active_since_valid);
  EXPECT_EQ(s.active_since_seq, 7u);
  EXPECT_EQ(s.controls, 1u);
  EXPECT_EQ(s.q_diag[0], 1.0);
  EXPECT_EQ(s.r_diag[2], 1.0);
}

TEST(ControlLoop, SwapTakesEffectExactlyAtTheNextStepAndAnswersAsAFreshLaw) {
  // GIVEN the classic law flying the paper's x0
  ControlLoop loop = makeLoop(ControllerKind::kClassic);
  Flight flight(&loop);
  for (int k = 0; k < 50; ++k) ASSERT_EQ(flight.step().kind, ControllerKind::kClassic);

  // WHEN a swap to modified is accepted between step 49 and step 50
  const SwapOutcome to_modified = loop.requestSwap(11, "modified", std::nullopt);
  ASSERT_EQ(to_modified.result, SwapOutcome::Result::kPending) << to_modified.message;
  EXPECT_EQ(loop.status().active, ControllerKind::kClassic);  // not before the next step

  // THEN step 50 is the modified law's, equal to a fresh modified law's answer at x_50
  const StepResult first = flight.step();
  EXPECT_TRUE(first.switched);
  EXPECT_EQ(first.kind, ControllerKind::kModified);
  EXPECT_EQ(first.request_id, 11u);
  control::ModifiedSdre fresh_modified(model::QuadrotorParams{}, weights(diagonals(1, 1)), {});
  expectSameControl(first.u, fresh_modified.compute(flight.lastState()).u);
  ControlLoopStatus s = loop.status();
  EXPECT_EQ(s.active, ControllerKind::kModified);
  EXPECT_EQ(s.active_since_seq, 50u);
  EXPECT_EQ(s.applied_request_id, 11u);
  EXPECT_EQ(s.swaps_applied, 1u);
  for (int k = 0; k < 29; ++k) {
    const StepResult r = flight.step();
    EXPECT_EQ(r.kind, ControllerKind::kModified);
    EXPECT_FALSE(r.switched);
  }

  // AND back to classic at step 80: a cold classic solve, as a freshly built law does
  ASSERT_EQ(loop.requestSwap(12, "classic", std::nullopt).result, SwapOutcome::Result::kPending);
  const StepResult back = flight.step();
  EXPECT_TRUE(back.switched);
  EXPECT_EQ(back.kind, ControllerKind::kClassic);
  control::ClassicSdre fresh_classic(model::QuadrotorParams{}, weights(diagonals(1, 1)), {});
  const control::ControlOutput fresh = fresh_classic.compute(flight.lastState());
  EXPECT_FALSE(fresh.diagnostics.warm_started);
  EXPECT_FALSE(back.diagnostics.warm_started);  // no stale warm start from steps 0..49
  expectSameControl(back.u, fresh.u);
  s = loop.status();
  EXPECT_EQ(s.active_since_seq, 80u);
  EXPECT_EQ(s.applied_request_id, 12u);
  EXPECT_EQ(s.swaps_applied, 2u);
  EXPECT_EQ(s.controls, 81u);  // every state answered, none skipped
  EXPECT_EQ(s.seq_gaps, 0u);
}

TEST(ControlLoop, RejectedRequestsLeaveTheRunningLawUntouched) {
  // GIVEN the modified law running, and a twin loop that never gets a request
  ControlLoop loop = makeLoop(ControllerKind::kModified);
  ControlLoop twin = makeLoop(ControllerKind::kModified);
  Flight flight(&loop);
  for (int k = 0; k < 10; ++k) {
    const model::State x = flight.state();
    flight.step();
    StepResult t;
    ASSERT_TRUE(twin.step(flight.seq() - 1, x, &t));
  }

  // WHEN requests with an unknown name, a NaN weight, a zero angle weight or R <= 0 arrive
  auto nan = diagonals(1, 1);
  nan.first[1] = std::numeric_limits<double>::quiet_NaN();
  auto zero_angle = diagonals(1, 1);
  zero_angle.first[2] = 0.0;
  auto negative_r = diagonals(1, 1);
  negative_r.second[0] = -1.0;
  const SwapOutcome unknown = loop.requestSwap(1, "pid", std::nullopt);
  const SwapOutcome bad_nan = loop.requestSwap(2, "classic", nan);
  const SwapOutcome bad_angle = loop.requestSwap(3, "classic", zero_angle);
  const SwapOutcome bad_r = loop.requestSwap(4, "modified", negative_r);

  // THEN each is rejected with a message naming what is wrong
  EXPECT_EQ(unknown.result, SwapOutcome::Result::kRejected);
  EXPECT_EQ(unknown.message, "unknown controller 'pid'; allowed: classic, modified");
  EXPECT_EQ(bad_nan.result, SwapOutcome::Result::kRejected);
  EXPECT_THAT(bad_nan.message, HasSubstr("q_diag[1]"));
  EXPECT_EQ(bad_angle.result, SwapOutcome::Result::kRejected);
  EXPECT_THAT(bad_angle.message, HasSubstr("q_diag[2]"));
  EXPECT_EQ(bad_r.result, SwapOutcome::Result::kRejected);
  EXPECT_THAT(bad_r.message, HasSubstr("r_diag[0]"));

  // AND the running law goes on exactly as if nothing had been asked
  for (int k = 0; k < 20; ++k) {
    const model::State x = flight.state();
    const StepResult r = flight.step();
    StepResult t;
    ASSERT_TRUE(twin.step(flight.seq() - 1, x, &t));
    EXPECT_EQ(r.kind, ControllerKind::kModified);
    EXPECT_FALSE(r.switched);
    EXPECT_EQ(r.generation, 0u);
    expectSameControl(r.u, t.u);
  }
  const ControlLoopStatus s = loop.status();
  EXPECT_EQ(s.swaps_rejected, 4u);
  EXPECT_EQ(s.swaps_applied, 0u);
  EXPECT_EQ(s.applied_request_id, 0u);
  EXPECT_EQ(s.active_since_seq, 0u);
}

TEST(ControlLoop, WeightsThatCannotFlyAtTheLoopRateAreRejectedAndChangeNothing) {
  // GIVEN classic at 1 kHz, with generation 1 (Q = 100 I) installed, and a twin without requests
  ControlLoop loop = makeLoop(ControllerKind::kClassic);
  ControlLoop twin = makeLoop(ControllerKind::kClassic);
  ASSERT_EQ(loop.requestSwap(1, "classic", diagonals(100, 1)).result,
            SwapOutcome::Result::kPending);
  ASSERT_EQ(twin.requestSwap(1, "classic", diagonals(100, 1)).result,
            SwapOutcome::Result::kPending);
  Flight flight(&loop);
  for (int k = 0; k < 10; ++k) {
    const model::State x = flight.state();
    flight.step();
    StepResult t;
    ASSERT_TRUE(twin.step(flight.seq() - 1, x, &t));
  }
  const std::size_t sets = loop.lawSetsHeld();
  // WHEN weights arrive whose sampled loop is unstable at 1 kHz, for either law
  const SwapOutcome classic = loop.requestSwap(2, "classic", diagonals(1e6, 1e-3));
  const SwapOutcome modified = loop.requestSwap(3, "modified", diagonals(1e6, 1e-3));
  // THEN both are rejected with the reason
  for (const SwapOutcome* o : {&classic, &modified}) {
    EXPECT_EQ(o->result, SwapOutcome::Result::kRejected);
    EXPECT_THAT(o->message, HasSubstr("the weights cannot fly: "));
    EXPECT_THAT(o->message, HasSubstr("at 1000 Hz"));
    EXPECT_THAT(o->message, HasSubstr("unstable"));
  }
  // AND the running law, its weights and generation are untouched, no law set was kept
  EXPECT_EQ(loop.lawSetsHeld(), sets);
  for (int k = 0; k < 20; ++k) {
    const model::State x = flight.state();
    const StepResult r = flight.step();
    StepResult t;
    ASSERT_TRUE(twin.step(flight.seq() - 1, x, &t));
    EXPECT_EQ(r.kind, ControllerKind::kClassic);
    EXPECT_FALSE(r.switched);
    EXPECT_EQ(r.generation, 1u);
    EXPECT_EQ(r.request_id, 1u);
    expectSameControl(r.u, t.u);
  }
  ControlLoopStatus s = loop.status();
  EXPECT_EQ(s.generation, 1u);
  EXPECT_EQ(s.q_diag[0], 100.0);
  EXPECT_EQ(s.swaps_rejected, 2u);
  // AND the next accepted weights get the next generation (a rejection uses none up)
  const SwapOutcome next = loop.requestSwap(4, "modified", diagonals(1, 100));
  ASSERT_EQ(next.result, SwapOutcome::Result::kPending) << next.message;
  EXPECT_EQ(next.generation, 2u);
}

TEST(ControlLoop, StartUpWeightsThatCannotFlyThrowWithTheReason) {
  // q = 1e6, r = 1e-3: unstable at 1 kHz with a period of delay
  try {
    ControlLoop loop(model::QuadrotorParams{}, control::AltitudeConfig{}, ControllerKind::kModified,
                     diagonals(1e6, 1e-3), control::LawAcceptance{1000.0, model::paperInitialState()});
    FAIL() << "accepted";
  } catch (const control::LawCheckError& e) {
    EXPECT_THAT(e.what(), HasSubstr("classic law: at 1000 Hz"));
    EXPECT_THAT(e.what(), HasSubstr("unstable"));
  }
  // Q = 100 I flies at 1 kHz but not at 10 Hz.
  EXPECT_NO_THROW(ControlLoop(model::QuadrotorParams{}, control::AltitudeConfig{},
                              ControllerKind::kClassic, diagonals(100, 1),
                              control::LawAcceptance{1000.0, model::paperInitialState()}));
  EXPECT_THROW(ControlLoop(model::QuadrotorParams{}, control::AltitudeConfig{},
                           ControllerKind::kClassic, diagonals(100, 1),
                           control::LawAcceptance{10.0, model::paperInitialState()}),
               control::LawCheckError);
}

TEST(ControlLoop, ARejectionDoesNotCancelAPendingRequest) {
  ControlLoop loop = makeLoop(ControllerKind::kClassic);
  Flight flight(&loop);
  flight.step();
  ASSERT_EQ(loop.requestSwap(5, "modified", std::nullopt).result, SwapOutcome::Result::kPending);
  ASSERT_EQ(loop.requestSwap(6, "lqr", std::nullopt).result, SwapOutcome::Result::kRejected);
  const StepResult r = flight.step();
  EXPECT_TRUE(r.switched);
  EXPECT_EQ(r.kind, ControllerKind::kModified);
  EXPECT_EQ(r.request_id, 5u);
}

TEST(ControlLoop, ANewerRequestSupersedesAPendingOne) {
  ControlLoop loop = makeLoop(ControllerKind::kClassic);
  Flight flight(&loop);
  flight.step();
  ASSERT_EQ(loop.requestSwap(21, "modified", diagonals(100, 1)).result,
            SwapOutcome::Result::kPending);
  const SwapOutcome second = loop.requestSwap(22, "modified", std::nullopt);
  ASSERT_EQ(second.result, SwapOutcome::Result::kPending);
  EXPECT_TRUE(second.superseded);
  EXPECT_EQ(second.superseded_request_id, 21u);
  // Without weights the target keeps the running law's weights, not the superseded request's.
  EXPECT_EQ(second.generation, 0u);
  const StepResult r = flight.step();
  EXPECT_EQ(r.request_id, 22u);
  EXPECT_EQ(r.kind, ControllerKind::kModified);
  EXPECT_EQ(r.generation, 0u);
  EXPECT_EQ(loop.status().q_diag[0], 1.0);
  EXPECT_EQ(loop.status().swaps_applied, 1u);
}

TEST(ControlLoop, NewWeightsChangeTheGainAndTheGeneration) {
  // GIVEN classic with Q = I, R = I
  ControlLoop loop = makeLoop(ControllerKind::kClassic);
  Flight flight(&loop);
  for (int k = 0; k < 20; ++k) flight.step();

  // WHEN classic is requested again with Q = 100 I
  const SwapOutcome o = loop.requestSwap(31, "classic", diagonals(100, 1));
  ASSERT_EQ(o.result, SwapOutcome::Result::kPending) << o.message;
  EXPECT_EQ(o.generation, 1u);
  const model::State x = flight.state();
  const StepResult r = flight.step();

  // THEN the next step is generation 1, equal to a fresh Q = 100 I law and unlike the old gain
  EXPECT_TRUE(r.switched);
  EXPECT_EQ(r.generation, 1u);
  control::ClassicSdre heavy(model::QuadrotorParams{}, weights(diagonals(100, 1)), {});
  control::ClassicSdre light(model::QuadrotorParams{}, weights(diagonals(1, 1)), {});
  expectSameControl(r.u, heavy.compute(x).u);
  EXPECT_GT((r.u.tail<3>() - light.compute(x).u.tail<3>()).norm(), 1e-3);
  ControlLoopStatus s = loop.status();
  EXPECT_EQ(s.generation, 1u);
  EXPECT_EQ(s.q_diag[4], 100.0);
  EXPECT_EQ(s.r_diag[1], 1.0);

  // AND a swap without weights keeps generation 1's weights
  ASSERT_EQ(loop.requestSwap(32, "modified", std::nullopt).result, SwapOutcome::Result::kPending);
  const StepResult m = flight.step();
  EXPECT_EQ(m.kind, ControllerKind::kModified);
  EXPECT_EQ(m.generation, 1u);
  control::ModifiedSdre heavy_modified(model::QuadrotorParams{}, weights(diagonals(100, 1)), {});
  expectSameControl(m.u, heavy_modified.compute(flight.lastState()).u);
  s = loop.status();
  EXPECT_EQ(s.q_diag[0], 100.0);
  EXPECT_EQ(s.generation, 1u);
}

TEST(ControlLoop, SwappingBackAndForthHoldsAtMostThreeLawSets) {
  ControlLoop loop = makeLoop(ControllerKind::kClassic);
  Flight flight(&loop);
  for (int k = 0; k < 40; ++k) {
    const char* name = k % 2 ? "classic" : "modified";
    ASSERT_EQ(loop.requestSwap(100 + k, name, diagonals(1.0 + k, 1)).result,
              SwapOutcome::Result::kPending);
    if (k % 3 != 0) flight.step();  // every third request is superseded before a step
    EXPECT_LE(loop.lawSetsHeld(), 3u);
  }
  const StepResult r = flight.step();
  EXPECT_EQ(r.request_id, 139u);
  EXPECT_EQ(loop.status().q_diag[0], 40.0);
}

TEST(ControlLoop, CountsSeqGapsAsMissedStatesAndAnswersResentStates) {
  ControlLoop loop = makeLoop(ControllerKind::kModified);
  const model::State x = model::paperInitialState();
  StepResult r;
  for (uint64_t seq : {0, 1, 5, 5, 6, 2, 3}) ASSERT_TRUE(loop.step(seq, x, &r));
  const ControlLoopStatus s = loop.status();
  EXPECT_EQ(s.seq_gaps, 3u);  // 2, 3, 4 missed; the repeat of 5 and the restart at 2 are not gaps
  EXPECT_EQ(s.controls, 7u);
  EXPECT_EQ(s.repeats, 1u);  // the second 5
  EXPECT_EQ(s.states, 7u);
}

// GIVEN the plant's writer and a foreign writer of the same vehicle interleaved WHEN the foreign
// seqs jump a million ahead and fall back THEN each writer's seqs are accounted on their own:
// the plant's stream has no gap, the foreign one counts jumps and regressions, never millions
// of missed states.
TEST(ControlLoop, AccountsSeqsPerWriterAndCountsJumpsAndRegressionsAsAnomalies) {
  ControlLoop loop = makeLoop(ControllerKind::kModified);
  const model::State x = model::paperInitialState();
  StepResult r;
  const uint64_t foreign[] = {1'000'000, 5, 3'000'000, 7, 7'000'000};
  for (uint64_t k = 0; k < 5; ++k) {
    ASSERT_TRUE(loop.step(100 + k, x, &r, 0));
    ASSERT_TRUE(loop.step(foreign[k], x, &r, 1));
  }
  ASSERT_TRUE(loop.step(104 + contract::kMaxSeqGap, x, &r, 0));  // the largest step counted
  ControlLoopStatus s = loop.status();
  EXPECT_EQ(s.seq_gaps, contract::kMaxSeqGap - 1);
  EXPECT_EQ(s.seq_jumps, 2u);        // 5 -> 3e6, 7 -> 7e6
  EXPECT_EQ(s.seq_regressions, 2u);  // 1e6 -> 5, 3e6 -> 7
  EXPECT_EQ(s.controls, 11u);
  EXPECT_EQ(s.repeats, 0u);
  // A slot given to a new writer starts afresh: no jump, no regression.
  loop.forgetWriter(1);
  ASSERT_TRUE(loop.step(2, x, &r, 1));
  s = loop.status();
  EXPECT_EQ(s.seq_jumps, 2u);
  EXPECT_EQ(s.seq_regressions, 2u);
}

// GIVEN the classic law flying the plant's states (slot 0, warm-started) WHEN a foreign writer
// (slot 1) interleaves states whose seq keeps going back THEN the plant's steps stay
// warm-started; WHEN the plant's own writer goes back (its new run) THEN the next step is cold;
// and a writer new to its slot starting at state 0 (a new plant run) is answered cold too.
TEST(ControlLoop, OnlyTheSteppedWritersNewRunResetsTheClassicWarmStart) {
  ControlLoop loop = makeLoop(ControllerKind::kClassic);
  Flight flight(&loop);
  for (int k = 0; k < 5; ++k) flight.step();
  StepResult r;
  for (int k = 0; k < 10; ++k) {
    ASSERT_TRUE(loop.step(1000 - static_cast<uint64_t>(k), flight.state(), &r, 1));
    EXPECT_TRUE(flight.step().diagnostics.warm_started) << k;
  }
  EXPECT_EQ(loop.status().seq_regressions, 9u);
  ASSERT_TRUE(loop.step(1, flight.state(), &r, 0));  // the plant's writer: back from 15 to 1
  EXPECT_FALSE(r.diagnostics.warm_started);
  ASSERT_TRUE(loop.step(2, flight.state(), &r, 0));
  EXPECT_TRUE(r.diagnostics.warm_started);
  loop.forgetWriter(2);
  ASSERT_TRUE(loop.step(0, model::paperInitialState(), &r, 2));
  EXPECT_FALSE(r.diagnostics.warm_started);
}

// GIVEN a state answered at seq n WHEN the plant resends it THEN the answer is the same one, not
// solved again (the classic warm start advances once per cycle), and a swap requested in between
// takes effect at the next new seq, not on the resend.
TEST(ControlLoop, AResentStateGetsTheSameAnswerWithoutASolveAndNoSwap) {
  ControlLoop loop = makeLoop(ControllerKind::kClassic);
  Flight flight(&loop);
  StepResult answered;
  for (int k = 0; k < 5; ++k) answered = flight.step();
  const uint64_t n = flight.seq() - 1;
  const model::State x_n = flight.lastState();
  StepResult first;
  // Re-step n as the plant would resend it: the state it already answered.
  ASSERT_TRUE(loop.step(n, x_n, &first));
  EXPECT_TRUE(first.repeated);
  EXPECT_EQ(first.u, answered.u);
  EXPECT_EQ(first.solve_time_ns, answered.solve_time_ns);
  ASSERT_EQ(loop.requestSwap(7, "modified", std::nullopt).result, SwapOutcome::Result::kPending);
  StepResult again;
  ASSERT_TRUE(loop.step(n, x_n, &again));
  EXPECT_TRUE(again.repeated);
  EXPECT_FALSE(again.switched);
  EXPECT_EQ(again.kind, ControllerKind::kClassic);
  EXPECT_EQ(again.u, first.u);
  EXPECT_EQ(again.solve_time_ns, first.solve_time_ns);
  ControlLoopStatus s = loop.status();
  EXPECT_EQ(s.repeats, 2u);
  EXPECT_EQ(s.controls, 7u);
  EXPECT_EQ(s.swaps_applied, 0u);
  // The next cycle is new: solved by the law the swap installs.
  const StepResult next = flight.step();
  EXPECT_FALSE(next.repeated);
  EXPECT_TRUE(next.switched);
  EXPECT_EQ(next.kind, ControllerKind::kModified);
  EXPECT_EQ(loop.status().active_since_seq, n + 1);
}

// GIVEN the last answered seq WHEN a state with that seq but other values arrives (a restarted
// plant) THEN it is solved, not answered from the last result.
TEST(ControlLoop, TheSameSeqWithAnotherStateIsSolved) {
  ControlLoop loop = makeLoop(ControllerKind::kModified);
  model::State x = model::paperInitialState();
  StepResult a, b;
  ASSERT_TRUE(loop.step(0, x, &a));
  x(6) += 0.1;
  ASSERT_TRUE(loop.step(0, x, &b));
  EXPECT_FALSE(b.repeated);
  EXPECT_NE(a.u, b.u);
  EXPECT_EQ(loop.status().repeats, 0u);
}

TEST(ControlLoop, ALawThatThrowsCountsASolveFailureAndPublishesNothing) {
  ControlLoop loop = makeLoop(ControllerKind::kClassic);
  model::State x = model::paperInitialState();
  x(3) = std::numeric_limits<double>::infinity();
  StepResult r;
  EXPECT_FALSE(loop.step(0, x, &r));
  EXPECT_THAT(std::string(r.error), HasSubstr("NaN or inf"));
  loop.countRejectedState();
  EXPECT_TRUE(loop.step(1, model::paperInitialState(), &r));
  EXPECT_STREQ(r.error, "");
  const ControlLoopStatus s = loop.status();
  EXPECT_EQ(s.solve_failures, 1u);
  EXPECT_EQ(s.controls, 1u);
  EXPECT_EQ(s.states_rejected, 1u);
  EXPECT_EQ(s.states, 3u);
}

// GIVEN states 0, 1, a rejected (non-finite) 2, then 3 WHEN they are counted THEN 2 arrived: no
// gap; another vehicle's state (no seq) leaves the tracking alone.
TEST(ControlLoop, ARejectedStateOfThisVehicleIsNoSeqGap) {
  ControlLoop loop = makeLoop(ControllerKind::kModified);
  const model::State x = model::paperInitialState();
  StepResult r;
  ASSERT_TRUE(loop.step(0, x, &r));
  ASSERT_TRUE(loop.step(1, x, &r));
  loop.countRejectedState(2);
  loop.countRejectedState();  // another vehicle's state
  ASSERT_TRUE(loop.step(3, x, &r));
  EXPECT_FALSE(r.repeated);
  ASSERT_TRUE(loop.step(6, x, &r));
  const ControlLoopStatus s = loop.status();
  EXPECT_EQ(s.seq_gaps, 2u);  // 4 and 5 only
  EXPECT_EQ(s.states_rejected, 2u);
  EXPECT_EQ(s.states, 6u);
}

TEST(ControlLoop, ConcurrentSwapsAreSeenWholeAndInRequestOrder) {
  // GIVEN one thread stepping 20000 states while another issues 200 swap requests (some with new
  // weights, some refused)
  constexpr int kSteps = 20000;
  constexpr int kRequests = 200;
  ControlLoop loop = makeLoop(ControllerKind::kClassic);
  struct Seen {
    ControllerKind kind;
    uint32_t generation;
    uint64_t request_id;
    bool switched;
    bool ok;
  };
  std::vector<Seen> seen(kSteps);
  struct Accepted {
    ControllerKind kind;
    uint32_t generation;
  };
  std::map<uint64_t, Accepted> accepted;
  std::vector<uint64_t> superseded;
  // Each side paces itself on the other (the stepper never runs more than two request strides
  // ahead), so that the requests land all over the run even on a loaded machine.
  constexpr int kStride = kSteps / (kRequests + 10);
  std::atomic<int> progress{0};
  std::atomic<int> issued{0};

  std::thread control([&] {
    model::State x = model::paperInitialState();
    x.segment<6>(6) *= 0.1;  // a moderate attitude: every law answers it
    StepResult r;
    for (int k = 0; k < kSteps; ++k) {
      while (issued.load() < kRequests && k > (issued.load() + 2) * kStride) {
        std::this_thread::yield();
      }
      x(6) = 0.05 * std::sin(1e-3 * k);
      const bool ok = loop.step(static_cast<uint64_t>(k), x, &r);
      seen[k] = {r.kind, r.generation, r.request_id, r.switched, ok};
      progress.store(k + 1, std::memory_order_relaxed);
    }
  });
  std::thread supervisor([&] {
    for (int i = 1; i <= kRequests; ++i) {
      // Spread the requests over the run; every seventh follows the previous one at once, so
      // that some are superseded while pending.
      if (i % 7 != 0) {
        while (progress.load(std::memory_order_relaxed) < i * kStride) {
          std::this_thread::yield();
        }
      }
      const uint64_t id = static_cast<uint64_t>(i);
      const char* name = i % 2 ? "modified" : "classic";
      std::optional<WeightDiagonals> w;
      if (i % 10 == 0) w = diagonals(1.0 + i / 10.0, 1.0);
      if (i % 25 == 0) name = "bogus";
      const SwapOutcome o = loop.requestSwap(id, name, w);
      if (o.result == SwapOutcome::Result::kPending) {
        accepted[id] = {o.kind, o.generation};
        if (o.superseded) superseded.push_back(o.superseded_request_id);
      }
      issued.store(i);
    }
  });
  control.join();
  supervisor.join();

  // THEN every step was answered, by one of the two laws, each as installed by an acknowledged
  // request (or the initial law), in request order, switching only where a swap was picked up
  EXPECT_EQ(accepted.size(), static_cast<std::size_t>(kRequests - kRequests / 25));
  uint64_t previous_id = 0;
  int switches = 0;
  for (int k = 0; k < kSteps; ++k) {
    const Seen& s = seen[k];
    ASSERT_TRUE(s.ok) << k;
    ASSERT_TRUE(s.kind == ControllerKind::kClassic || s.kind == ControllerKind::kModified);
    if (s.request_id == 0) {
      ASSERT_EQ(s.kind, ControllerKind::kClassic) << k;
      ASSERT_EQ(s.generation, 0u) << k;
    } else {
      const auto it = accepted.find(s.request_id);
      ASSERT_NE(it, accepted.end()) << "step " << k << " ran unacknowledged " << s.request_id;
      ASSERT_EQ(s.kind, it->second.kind) << k;
      ASSERT_EQ(s.generation, it->second.generation) << k;
    }
    ASSERT_GE(s.request_id, previous_id) << k;
    ASSERT_EQ(s.switched, s.request_id != previous_id) << k;
    switches += s.switched ? 1 : 0;
    previous_id = s.request_id;
  }
  for (uint64_t id : superseded) {
    for (const Seen& s : seen) ASSERT_NE(s.request_id, id) << "superseded request " << id;
  }
  const ControlLoopStatus status = loop.status();
  EXPECT_EQ(status.swaps_applied, static_cast<uint64_t>(switches));
  // Each acknowledged request was applied, superseded, or (only the last) is still pending.
  const std::size_t still_pending = previous_id != accepted.rbegin()->first ? 1 : 0;
  EXPECT_EQ(status.swaps_applied + superseded.size() + still_pending, accepted.size());
  EXPECT_EQ(status.swaps_rejected, static_cast<uint64_t>(kRequests / 25));
  EXPECT_EQ(status.controls, static_cast<uint64_t>(kSteps));
  EXPECT_EQ(status.applied_request_id, previous_id);
  EXPECT_GT(switches, 50);  // the requests really interleaved with the steps
  EXPECT_LE(loop.lawSetsHeld(), 3u);
}

}  // namespace
}  // namespace quad::controller
