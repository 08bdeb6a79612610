// PlantCore without a network: control classification, zero-order hold, failsafe, reports, the
// trajectory CSV, and that a lockstep run reproduces sim::simulate bit for bit.
#include "services/plant/plant_core.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/control/sdre.h"
#include "common/sim/closed_loop.h"
#include "services/contract/codes.h"
#include "services/plant/periodic_schedule.h"
#include "services/plant/trajectory_writer.h"

namespace quad::plant {
namespace {

class RowCollector : public TrajectorySink {
 public:
  void append(const TrajectoryRow& row) override { rows.push_back(row); }
  std::vector<TrajectoryRow> rows;
};

PlantCoreOptions realtimeOptions(unsigned failsafe_after = 20) {
  PlantCoreOptions o;
  o.vehicle_id = 7;
  o.dt_s = 1e-3;
  o.failsafe_after_periods = failsafe_after;
  return o;
}

ControlSample control(uint64_t seq, double u1 = 5.0, double u2 = 0.1) {
  ControlSample c;
  c.vehicle_id = 7;
  c.state_seq = seq;
  c.state_stamp_ns = 1000;
  c.u = {u1, u2, -0.2, 0.05};
  c.solve_time_ns = 42;
  c.controller = contract::kLawModified;
  c.source_time_ns = 5000;
  return c;
}

Verdict deliver(PlantCore& core, const ControlSample& c) {
  return core.onControl(c, /*steady_now_ns=*/1500, /*system_now_ns=*/5300).verdict;
}

TEST(PlantCoreClassification, OnTimeDuplicateLateAndFutureFollowTheOpenCycle) {
  // GIVEN a plant at state 0
  PlantCore core(realtimeOptions());
  // THEN an answer to 0 is on time, a second one a duplicate, an answer to 1 from the future
  EXPECT_EQ(deliver(core, control(0)), Verdict::kOnTime);
  EXPECT_TRUE(core.hasAnswer());
  EXPECT_EQ(deliver(core, control(0)), Verdict::kDuplicate);
  EXPECT_EQ(deliver(core, control(1)), Verdict::kRejectedFuture);
  // WHEN it steps to 1, 2, 3 without answers to 1 and 2
  core.step();
  core.step();
  core.step();
  // THEN answers to 1 and 2 are late (even out of order), repeated ones duplicates
  EXPECT_EQ(deliver(core, control(2)), Verdict::kLate);
  EXPECT_EQ(deliver(core, control(1)), Verdict::kLate);
  EXPECT_EQ(deliver(core, control(1)), Verdict::kDuplicate);
  EXPECT_EQ(deliver(core, control(0)), Verdict::kDuplicate);
  EXPECT_EQ(deliver(core, control(3)), Verdict::kOnTime);
  const Counters c = core.counters();
  EXPECT_EQ(c.controls_on_time, 1u);  // counted when applied: only 0 so far
  EXPECT_EQ(c.controls_late, 2u);
  EXPECT_EQ(c.controls_duplicate, 3u);
  EXPECT_EQ(c.controls_rejected, 1u);
  EXPECT_EQ(c.controls_missing, 2u);
  EXPECT_EQ(c.cycles, 3u);
}

TEST(PlantCoreClassification, RejectsBadValuesNamingTheEntryAndIgnoresOtherVehicles) {
  PlantCore core(realtimeOptions());
  ControlSample nan = control(0);
  nan.u[1] = std::numeric_limits<double>::quiet_NaN();
  ControlResult r = core.onControl(nan, 0, 0);
  EXPECT_EQ(r.verdict, Verdict::kRejectedValue);
  EXPECT_EQ(r.field, 1);
  EXPECT_EQ(r.reason, RejectReason::kNotFinite);

  r = core.onControl(control(0, -0.5), 0, 0);
  EXPECT_EQ(r.verdict, Verdict::kRejectedValue);
  EXPECT_EQ(r.field, 0);
  EXPECT_EQ(r.reason, RejectReason::kNegativeThrust);

  ControlSample big = control(0);
  big.u[2] = -2e6;
  r = core.onControl(big, 0, 0);
  EXPECT_EQ(r.reason, RejectReason::kTooLarge);
  EXPECT_EQ(r.field, 2);
  EXPECT_EQ(r.value, -2e6);

  ControlSample law = control(0);
  law.controller = 9;
  EXPECT_EQ(core.onControl(law, 0, 0).reason, RejectReason::kUnknownController);

  ControlSample other = control(0);
  other.vehicle_id = 8;
  EXPECT_EQ(deliver(core, other), Verdict::kWrongVehicle);

  // None of them answered state 0: a valid control still does.
  EXPECT_FALSE(core.hasAnswer());
  EXPECT_EQ(deliver(core, control(0)), Verdict::kOnTime);
  const Counters c = core.counters();
  EXPECT_EQ(c.controls_rejected, 4u);
  EXPECT_EQ(c.wrong_vehicle, 1u);
  EXPECT_STREQ(rejectRule(RejectReason::kNegativeThrust), "the collective thrust must be >= 0 [N]");
}

TEST(PlantCoreStep, HoldsThePreviousInputWhenAControlIsMissing) {
  PlantCore core(realtimeOptions());
  RowCollector rows;
  core.setTrajectorySink(&rows);
  ASSERT_EQ(deliver(core, control(0, 5.0, 0.1)), Verdict::kOnTime);
  const model::State x0 = core.state().x;
  const StepEvents first = core.step();
  EXPECT_TRUE(first.on_time);
  // The state follows the model with the received input.
  const model::Input u0(5.0, 0.1, -0.2, 0.05);
  EXPECT_EQ(core.state().x, core.model().step(x0, core.model().actuate(u0), 1e-3));
  EXPECT_EQ(core.state().seq, 1u);
  EXPECT_EQ(core.state().u_applied, u0);
  EXPECT_EQ(core.state().answered_seq, 0u);

  // No answer to 1: the input answering 0 is held.
  const StepEvents second = core.step();
  EXPECT_FALSE(second.on_time);
  EXPECT_EQ(second.missing_run, 1u);
  EXPECT_EQ(second.held_answered_seq, 0);
  ASSERT_EQ(rows.rows.size(), 2u);
  EXPECT_EQ(rows.rows[1].u, u0);
  EXPECT_EQ(rows.rows[1].answered_seq, 0);
  EXPECT_EQ(rows.rows[1].controller, contract::kLawModified);
  EXPECT_FALSE(rows.rows[1].failsafe);
  EXPECT_DOUBLE_EQ(core.state().t, 2e-3);
  EXPECT_EQ(core.counters().controls_missing, 1u);
}

TEST(PlantCoreFailsafe, HoversAfterKMissingPeriodsAndLeavesAtTheFirstOnTimeControl) {
  // GIVEN failsafe_after_periods = 3 and a control for state 0
  PlantCore core(realtimeOptions(3));
  RowCollector rows;
  core.setTrajectorySink(&rows);
  deliver(core, control(0));
  core.step();  // 0 -> 1 on time
  // WHEN states 1, 2, 3 get no answer
  EXPECT_FALSE(core.step().failsafe_entered);  // 1: held
  EXPECT_FALSE(core.step().failsafe_entered);  // 2: held
  const StepEvents entered = core.step();      // 3: third missing period
  // THEN the failsafe starts at seq 3 with hover thrust and zero torques
  EXPECT_TRUE(entered.failsafe_entered);
  EXPECT_EQ(entered.seq, 3u);
  EXPECT_EQ(entered.missing_run, 3u);
  const model::Input hover(0.5 * 9.81, 0, 0, 0);
  EXPECT_EQ(rows.rows[3].u, hover);
  EXPECT_TRUE(rows.rows[3].failsafe);
  EXPECT_EQ(rows.rows[3].answered_seq, -1);
  EXPECT_EQ(rows.rows[3].controller, kNoController);
  EXPECT_TRUE(core.state().flags & contract::kStateFailsafe);
  EXPECT_EQ(core.state().answered_seq, 0u);  // the last answered seq
  core.step();                               // 4: still failsafe
  EXPECT_TRUE(core.counters().failsafe_active);
  // A late answer does not end it; an on-time one does.
  EXPECT_EQ(deliver(core, control(4)), Verdict::kLate);
  EXPECT_EQ(deliver(core, control(5, 6.0)), Verdict::kOnTime);
  const StepEvents left = core.step();
  EXPECT_TRUE(left.failsafe_left);
  EXPECT_EQ(left.seq, 5u);
  EXPECT_EQ(left.failsafe_run, 2u);
  EXPECT_FALSE(core.state().flags & contract::kStateFailsafe);
  EXPECT_EQ(rows.rows[5].u(0), 6.0);
  const Counters c = core.counters();
  EXPECT_EQ(c.failsafe_entries, 1u);
  EXPECT_EQ(c.failsafe_exits, 1u);
  EXPECT_EQ(c.failsafe_cycles, 2u);
  EXPECT_EQ(c.controls_missing, 4u);
  EXPECT_EQ(c.controls_on_time, 2u);
  EXPECT_FALSE(c.failsafe_active);
}

TEST(PlantCoreEnvelope, RefusesAStateOutsideTheEnvelopeAndEndsTheRun) {
  // GIVEN a plant whose torque control is huge but below the control limit (kMaxAbsInput)
  PlantCoreOptions o = realtimeOptions();
  o.steps = 1000;
  PlantCore core(o);
  RowCollector rows;
  core.setTrajectorySink(&rows);
  ControlSample huge = control(0, 5.0, 0.9 * kMaxAbsInput);
  // WHEN it steps with it, answered on time every cycle, until the core refuses a state
  uint64_t seq = 0;
  for (; seq < 50 && !core.terminal(); ++seq) {
    huge.state_seq = seq;
    ASSERT_EQ(deliver(core, huge), Verdict::kOnTime);
    const model::State before = core.state().x;
    core.step();
    // THEN every state it holds (and would publish) is finite and inside the envelope
    ASSERT_TRUE(core.state().x.allFinite()) << "seq " << core.state().seq;
    ASSERT_FALSE(model::checkEnvelope(core.state().x, o.envelope));
    if (core.terminal()) {
      EXPECT_EQ(core.state().x, before);
    }
  }
  ASSERT_TRUE(core.terminal().has_value());
  const TerminalState& t = *core.terminal();
  // The rate phidot = l/Ix u2 dt = 33 333 rad/s after one step: the first step is refused.
  EXPECT_EQ(t.from_seq, 0u);
  EXPECT_EQ(t.violation.index, 7);
  EXPECT_EQ(t.violation.limit, o.envelope.max_abs_angular_rate_radps);
  EXPECT_GT(t.violation.value, 1e4);
  EXPECT_EQ(t.u(1), 0.9 * kMaxAbsInput);
  EXPECT_EQ(model::describe(t.violation).rfind("x[7] (phidot) = ", 0), 0u);
  EXPECT_EQ(core.state().seq, 0u);
  EXPECT_EQ(core.state().x, o.x0);
  const Counters c = core.counters();
  EXPECT_TRUE(c.state_envelope_exceeded);
  EXPECT_EQ(c.cycles, 0u);
  // The run is over: controls are ignored and finish() appends no second row for state 0.
  huge.state_seq = 0;
  EXPECT_EQ(deliver(core, huge), Verdict::kIgnored);
  EXPECT_FALSE(core.finish());
  ASSERT_EQ(rows.rows.size(), 1u);
  EXPECT_EQ(rows.rows[0].seq, 0u);
}

TEST(PlantCoreEnvelope, CatchesNonFiniteStatesAndTheBoundOfEveryComponent) {
  model::StateEnvelope e;
  e.max_abs_position_m = 10;
  e.max_abs_velocity_mps = 5;
  e.max_abs_angle_rad = 2;
  e.max_abs_angular_rate_radps = 3;
  EXPECT_FALSE(model::checkEnvelope(model::State::Zero(), e));
  const double limits[12] = {10, 5, 10, 5, 10, 5, 2, 3, 2, 3, 2, 3};
  for (int i = 0; i < 12; ++i) {
    SCOPED_TRACE(i);
    model::State x = model::State::Zero();
    x(i) = -limits[i];  // on the bound: inside
    EXPECT_FALSE(model::checkEnvelope(x, e));
    x(i) = std::nextafter(limits[i], 1e9);
    const model::EnvelopeViolation v = model::checkEnvelope(x, e);
    EXPECT_EQ(v.index, i);
    EXPECT_EQ(v.limit, limits[i]);
    for (const double bad : {std::numeric_limits<double>::quiet_NaN(),
                             std::numeric_limits<double>::infinity(),
                             -std::numeric_limits<double>::infinity()}) {
      x(i) = bad;
      EXPECT_EQ(model::checkEnvelope(x, e).index, i);
    }
  }
  model::State x = model::State::Zero();
  x(9) = std::numeric_limits<double>::quiet_NaN();
  x(10) = 100.0;
  // The first component outside is named, with its unit.
  EXPECT_EQ(model::describe(model::checkEnvelope(x, e)),
            "x[9] (thetadot) = nan rad/s: must be finite and |thetadot| <= 3 rad/s");
  e.max_abs_angle_rad = 0.0;
  EXPECT_THROW(model::validate(e), std::invalid_argument);
}

TEST(PlantCoreEnvelope, RefusesAnInitialStateOutsideTheEnvelope) {
  PlantCoreOptions o = realtimeOptions();
  o.x0(1) = 2e3;  // xdot beyond the default 1e3 m/s
  EXPECT_THROW(PlantCore core(o), std::invalid_argument);
  o.x0(1) = 0.0;
  o.envelope.max_abs_position_m = -1.0;
  EXPECT_THROW(PlantCore core(o), std::invalid_argument);
}

// GIVEN a controller whose clock is 37 ms ahead of the plant's WHEN its controls arrive THEN
// each loop sample carries its one-way delays with that offset removed, the offset estimate is
// the offset within its bound, and a control whose stamps cannot be one exchange is refused
// (counted) and a rejected control is not an exchange at all.
TEST(PlantCoreReport, OneWayDelaysPerDirectionWithTheClockOffsetRemoved) {
  PlantCore core(realtimeOptions(1000));
  constexpr int64_t kShift = 37'000'000;
  ControlSample c = control(0);
  c.state_source_time_ns = 1000;              // t1, plant clock
  c.state_reception_time_ns = 1100 + kShift;  // t2: 100 ns on the way there
  c.source_time_ns = 1120 + kShift;           // t3: 20 ns in the controller
  ASSERT_EQ(core.onControl(c, 1500, /*t4=*/1180).verdict, Verdict::kOnTime);  // 60 ns back
  const ReportBatch b = core.takeReport();
  ASSERT_EQ(b.count, 1u);
  // Asymmetric delays look like 20 ns more offset: each direction is off by half the
  // asymmetry (80 = 100 - 20 = 60 + 20), within the bound, 80 = (100 + 60) / 2.
  EXPECT_EQ(b.samples[0].to_controller_ns, 80);
  EXPECT_EQ(b.samples[0].to_plant_ns, 80);
  ASSERT_TRUE(b.clock.valid);
  EXPECT_DOUBLE_EQ(b.clock.offset_ns, kShift + 20.0);
  EXPECT_DOUBLE_EQ(b.clock.bound_ns, 80.0);
  EXPECT_LE(std::abs(b.clock.offset_ns - kShift), b.clock.bound_ns);

  core.step();
  ControlSample impossible = control(1);
  impossible.state_source_time_ns = 2000;
  impossible.state_reception_time_ns = 2200 + kShift;
  impossible.source_time_ns = 2100 + kShift;  // answered before it was received
  ASSERT_EQ(core.onControl(impossible, 1500, 2300).verdict, Verdict::kOnTime);
  core.step();
  ControlSample bad_value = control(2, std::nan(""));
  ASSERT_EQ(core.onControl(bad_value, 1500, 3300).verdict, Verdict::kRejectedValue);
  const ReportBatch b2 = core.takeReport();
  ASSERT_EQ(b2.count, 1u);  // the impossible one is still a loop sample, without one-way delays
  EXPECT_EQ(b2.samples[0].to_controller_ns, -1);
  EXPECT_EQ(b2.samples[0].to_plant_ns, -1);
  const OneWayReport ow = core.oneWay();
  EXPECT_EQ(ow.exchanges_refused, 1u);
  EXPECT_EQ(ow.to_controller.count, 1u);
  EXPECT_EQ(ow.to_plant.p50, 80);
  EXPECT_EQ(ow.clock.exchanges, 1u);
}

// GIVEN a primary whose clock agrees with the plant's WHEN a standby whose clock is 5 ms ahead
// takes over THEN the estimate starts again from the standby's exchanges (a window that mixed
// both clocks would keep the primary's offset for its 10 s), and the restart is counted.
TEST(PlantCoreReport, AnotherControlWriterStartsTheClockEstimateAgain) {
  PlantCore core(realtimeOptions(1000));
  const auto answer = [&](uint64_t seq, uint8_t writer, int64_t shift, int64_t t1) {
    ControlSample c = control(seq);
    c.writer[0] = writer;
    c.state_source_time_ns = t1;
    c.state_reception_time_ns = t1 + 100 + shift;
    c.source_time_ns = t1 + 110 + shift;
    return core.onControl(c, 1500, t1 + 210).verdict;
  };
  constexpr int64_t kStandbyAhead = 5'000'000;
  ASSERT_EQ(answer(0, 1, 0, 1'000'000), Verdict::kOnTime);
  core.step();
  // the same round trip: a window shared by both clocks would keep the first, the primary's
  ASSERT_EQ(answer(1, 2, kStandbyAhead, 2'000'000 - 500), Verdict::kOnTime);
  const OneWayReport ow = core.oneWay();
  EXPECT_EQ(ow.clock_restarts, 1u);
  EXPECT_EQ(ow.clock.exchanges, 1u);
  EXPECT_NEAR(ow.clock.offset_ns, static_cast<double>(kStandbyAhead), ow.clock.bound_ns);
  core.step();
  ASSERT_EQ(answer(2, 2, kStandbyAhead, 3'000'000), Verdict::kOnTime);
  EXPECT_EQ(core.oneWay().clock_restarts, 1u);  // the same writer again: no restart
  EXPECT_EQ(core.oneWay().clock.exchanges, 2u);
}

TEST(PlantCoreReport, CarriesEverySampleOnceAndCountsTheOverflow) {
  PlantCore core(realtimeOptions(1000));
  deliver(core, control(0));
  LoopSampleData first;
  {
    const ReportBatch b = core.takeReport();
    ASSERT_EQ(b.count, 1u);
    first = b.samples[0];
  }
  EXPECT_EQ(first.seq, 0u);
  EXPECT_EQ(first.loop_latency_ns, 500);     // 1500 - echoed stamp 1000
  EXPECT_EQ(first.control_one_way_ns, 300);  // 5300 - source time 5000
  EXPECT_EQ(first.solve_time_ns, 42);
  EXPECT_EQ(first.controller, contract::kLawModified);
  EXPECT_FALSE(first.late);
  EXPECT_EQ(core.takeReport().count, 0u);

  // 600 answered cycles between two reports: 512 carried, 88 dropped (counted).
  for (uint64_t n = 0; n < 600; ++n) {
    core.step();
    ASSERT_EQ(deliver(core, control(n + 1)), Verdict::kOnTime);
  }
  const ReportBatch b = core.takeReport();
  EXPECT_EQ(b.count, kMaxReportSamples);
  EXPECT_EQ(b.counters.samples_dropped, 88u);
  EXPECT_EQ(b.samples[511].seq, 512u);
  EXPECT_EQ(core.latency().count, 601u);
  EXPECT_EQ(core.latency().p50, 500);
}

TEST(PlantCoreRealtime, IgnoresControlsOnceTheFinalStateIsPublished) {
  PlantCoreOptions o = realtimeOptions();
  o.steps = 2;
  PlantCore core(o);
  RowCollector rows;
  core.setTrajectorySink(&rows);
  deliver(core, control(0));
  core.step();
  deliver(core, control(1, 7.0));
  core.step();
  EXPECT_EQ(core.state().seq, 2u);
  EXPECT_EQ(deliver(core, control(2)), Verdict::kIgnored);
  EXPECT_FALSE(core.finish());
  ASSERT_EQ(rows.rows.size(), 3u);    // states 0, 1, 2
  EXPECT_EQ(rows.rows[2].u(0), 7.0);  // the held input
  EXPECT_EQ(rows.rows[2].answered_seq, 1);
  EXPECT_EQ(core.counters().controls_on_time, 2u);
}

// ---- plant.max_control_age_periods: late controls applied in real time ----------------------

PlantCoreOptions lateOptions(long max_age, unsigned failsafe_after = 20) {
  PlantCoreOptions o = realtimeOptions(failsafe_after);
  o.max_control_age_periods = max_age;
  return o;
}

/// Flies `steps` cycles answering each state `delay` periods late (state 0 on time, as the
/// runner's start-up wait gives it); returns the rows.
std::vector<TrajectoryRow> flyWithConstantDelay(PlantCore& core, uint64_t delay, uint64_t steps) {
  RowCollector rows;
  core.setTrajectorySink(&rows);
  EXPECT_EQ(deliver(core, control(0)), Verdict::kOnTime);
  for (uint64_t n = 0; n < steps; ++n) {
    if (n > delay) deliver(core, control(n - delay, 5.0 + 1e-3 * static_cast<double>(n)));
    core.step();
  }
  core.setTrajectorySink(nullptr);
  return rows.rows;
}

TEST(PlantCoreLateControls, ALateControlWithinTheMaxAgeIsTheNextStepsInput) {
  // GIVEN N = 5, state 0 answered on time and states 1-3 unanswered (cycle 4 open)
  PlantCore core(lateOptions(5));
  RowCollector rows;
  core.setTrajectorySink(&rows);
  deliver(core, control(0, 5.0));
  for (int k = 0; k < 4; ++k) core.step();
  // WHEN the answer to state 2 arrives (age 2)
  EXPECT_EQ(deliver(core, control(2, 6.0)), Verdict::kLateTaken);
  EXPECT_FALSE(core.hasAnswer());  // the open cycle's own answer has not come
  const StepEvents ev = core.step();
  // THEN it is the input of step 4 -> 5, and the state and row name state 2 as answered
  EXPECT_TRUE(ev.applied_late);
  EXPECT_FALSE(ev.on_time);
  EXPECT_EQ(ev.missing_run, 0u);
  ASSERT_EQ(rows.rows.size(), 5u);
  EXPECT_EQ(rows.rows[4].u(0), 6.0);
  EXPECT_EQ(rows.rows[4].answered_seq, 2);
  EXPECT_EQ(rows.rows[4].controller, contract::kLawModified);
  EXPECT_EQ(core.state().answered_seq, 2u);
  EXPECT_EQ(core.state().u_applied(0), 6.0);
  // AND it stays held while nothing fresher comes
  core.step();
  EXPECT_EQ(rows.rows[5].answered_seq, 2);
  const Counters c = core.counters();
  EXPECT_EQ(c.controls_applied_late, 1u);
  EXPECT_EQ(c.controls_on_time, 1u);
  EXPECT_EQ(c.controls_late, 0u);
  EXPECT_EQ(c.controls_missing, 4u);    // cycles 1, 2, 3 and 5
  EXPECT_EQ(core.latency().count, 2u);  // the late one's loop sample is recorded
}

TEST(PlantCoreLateControls, BeyondTheMaxAgeOrOlderThanTheHeldOneALateControlIsDiscarded) {
  // GIVEN N = 2 and cycle 5 open, the answer to state 0 held
  PlantCore core(lateOptions(2));
  RowCollector rows;
  core.setTrajectorySink(&rows);
  deliver(core, control(0, 5.0));
  for (int k = 0; k < 5; ++k) core.step();
  // WHEN the answer to state 2 arrives (age 3)
  // THEN it is late and discarded: step 5 holds the answer to 0
  EXPECT_EQ(deliver(core, control(2, 6.0)), Verdict::kLate);
  core.step();
  EXPECT_EQ(rows.rows[5].answered_seq, 0);
  // WHEN (cycle 6) the answer to 5 is taken, then 4 (reordered, older than the taken one) and a
  // second answer to 5 arrive
  EXPECT_EQ(deliver(core, control(5, 7.0)), Verdict::kLateTaken);
  EXPECT_EQ(deliver(core, control(4, 8.0)), Verdict::kLate);
  EXPECT_EQ(deliver(core, control(5, 9.0)), Verdict::kDuplicate);
  core.step();
  // THEN step 6 applies the answer to 5, and later the answer to 4 (older than held) is late
  EXPECT_EQ(rows.rows[6].answered_seq, 5);
  EXPECT_EQ(rows.rows[6].u(0), 7.0);
  EXPECT_EQ(deliver(core, control(6, 8.0)), Verdict::kLateTaken);  // 6 > 5, age 1
  core.step();
  EXPECT_EQ(rows.rows[7].answered_seq, 6);
  EXPECT_EQ(deliver(core, control(3)), Verdict::kLate);  // age 5 > N and older than 6
  const Counters c = core.counters();
  EXPECT_EQ(c.controls_applied_late, 2u);
  EXPECT_EQ(c.controls_late, 3u);
  EXPECT_EQ(c.controls_duplicate, 1u);
}

TEST(PlantCoreLateControls, ANewerControlInTheSameCycleReplacesATakenOneWhichCountsLate) {
  // GIVEN N = 10, cycle 5 open, the answer to state 0 held
  PlantCore core(lateOptions(10));
  RowCollector rows;
  core.setTrajectorySink(&rows);
  deliver(core, control(0, 5.0));
  for (int k = 0; k < 5; ++k) core.step();
  // WHEN the answers to 2, then 3, then 5 (on time) arrive in the cycle
  EXPECT_EQ(deliver(core, control(2, 6.0)), Verdict::kLateTaken);
  EXPECT_EQ(deliver(core, control(3, 7.0)), Verdict::kLateTaken);
  EXPECT_EQ(deliver(core, control(5, 8.0)), Verdict::kOnTime);
  const StepEvents ev = core.step();
  // THEN the step applies the newest, on time; the two replaced ones count as late
  EXPECT_TRUE(ev.on_time);
  EXPECT_EQ(rows.rows[5].answered_seq, 5);
  EXPECT_EQ(rows.rows[5].u(0), 8.0);
  // AND an answer taken in the open cycle when the run ends is never applied: late
  EXPECT_EQ(deliver(core, control(4, 9.0)), Verdict::kLate);  // older than held 5
  core.step();                                                // cycle 6 -> 7
  EXPECT_EQ(deliver(core, control(6, 9.0)), Verdict::kLateTaken);
  core.finish();
  EXPECT_EQ(rows.rows.back().answered_seq, 5);
  const Counters c = core.counters();
  EXPECT_EQ(c.controls_on_time, 2u);
  EXPECT_EQ(c.controls_applied_late, 0u);
  EXPECT_EQ(c.controls_late, 4u);  // 2 and 3 replaced, 4 older, 6 unapplied
}

TEST(PlantCoreLateControls, AStreamOfLateButFreshControlsNeverEntersTheFailsafe) {
  // GIVEN failsafe after 4 periods and every answer 3 periods late (after state 0's)
  // WHEN N = 10: THEN no failsafe, every cycle from 4 on applies the answer to n - 3
  PlantCore late(lateOptions(10, 4));
  const std::vector<TrajectoryRow> rows = flyWithConstantDelay(late, 3, 200);
  ASSERT_EQ(rows.size(), 200u);
  for (uint64_t n = 4; n < rows.size(); ++n) {
    ASSERT_EQ(rows[n].answered_seq, static_cast<int64_t>(n - 3)) << "row " << n;
    ASSERT_FALSE(rows[n].failsafe) << "row " << n;
  }
  const Counters c = late.counters();
  EXPECT_EQ(c.failsafe_entries, 0u);
  EXPECT_EQ(c.controls_applied_late, 196u);
  EXPECT_EQ(c.controls_missing, 3u);  // cycles 1-3, before the first late answer
  EXPECT_EQ(c.controls_late, 0u);
  // WHEN N = 0 (the default) the same stream is all late: THEN the failsafe starts at cycle 4
  // and never ends
  PlantCore strict(realtimeOptions(4));
  const std::vector<TrajectoryRow> strict_rows = flyWithConstantDelay(strict, 3, 200);
  const Counters s = strict.counters();
  EXPECT_EQ(s.failsafe_entries, 1u);
  EXPECT_EQ(s.failsafe_exits, 0u);
  EXPECT_EQ(s.controls_late, 196u);
  EXPECT_EQ(s.controls_applied_late, 0u);
  EXPECT_TRUE(strict_rows.back().failsafe);
  // AND N = 2 is too little for a delay of 3: the same as N = 0
  PlantCore short_age(lateOptions(2, 4));
  flyWithConstantDelay(short_age, 3, 200);
  EXPECT_EQ(short_age.counters().failsafe_entries, 1u);
  EXPECT_EQ(short_age.counters().controls_applied_late, 0u);
}

TEST(PlantCoreLateControls, TheFailsafeEndsAtTheFirstFreshLateControl) {
  // GIVEN N = 10, failsafe after 3 periods, entered at cycle 3
  PlantCore core(lateOptions(10, 3));
  RowCollector rows;
  core.setTrajectorySink(&rows);
  deliver(core, control(0));
  core.step();
  core.step();
  core.step();
  ASSERT_TRUE(core.step().failsafe_entered);
  core.step();  // 4: failsafe
  // WHEN (cycle 5) the answer to state 2 arrives
  ASSERT_EQ(deliver(core, control(2, 6.5)), Verdict::kLateTaken);
  const StepEvents ev = core.step();
  // THEN the failsafe ends at that step, which applies it
  EXPECT_TRUE(ev.failsafe_left);
  EXPECT_TRUE(ev.applied_late);
  EXPECT_EQ(ev.failsafe_run, 2u);
  EXPECT_FALSE(rows.rows[5].failsafe);
  EXPECT_EQ(rows.rows[5].u(0), 6.5);
  EXPECT_EQ(rows.rows[5].answered_seq, 2);
  EXPECT_FALSE(core.state().flags & contract::kStateFailsafe);
  EXPECT_EQ(core.counters().failsafe_exits, 1u);
}

TEST(PlantCoreLateControls, RefusesAMaxAgeInLockstepOrBeyondTheBound) {
  PlantCoreOptions o = lateOptions(kMaxControlAgePeriods);
  EXPECT_NO_THROW(PlantCore{o});
  o.max_control_age_periods = kMaxControlAgePeriods + 1;
  EXPECT_THROW(PlantCore{o}, std::invalid_argument);
  o.max_control_age_periods = -1;
  EXPECT_THROW(PlantCore{o}, std::invalid_argument);
  o.max_control_age_periods = 3;
  o.lockstep = true;
  EXPECT_THROW(PlantCore{o}, std::invalid_argument);
}

// The state writer's deadline is kept on the plant's clock from the published states, apart
// from Fast DDS's own count, which is passed through as it comes (services/runtime/
// deadline_counter.h says why the two differ).
TEST(PlantCoreRealtime, CountsStateDeadlineMissesFromThePublicationTimes) {
  PlantCoreOptions o = realtimeOptions();
  o.state_deadline_ns = 5'000'000;
  PlantCore core(o);
  core.addDdsDeadlineMisses(4);  // before the first step: the loop is not running, not counted
  core.step();
  core.statePublished(1'000'000);
  core.statePublished(5'900'000);   // 4.9 ms: met
  core.statePublished(17'000'000);  // 11.1 ms: two deadlines passed
  core.addDdsDeadlineMisses(3);
  const Counters c = core.counters();
  EXPECT_EQ(c.deadline_misses, 2u);
  EXPECT_EQ(c.state_gap_max_ns, 11'100'000);
  EXPECT_EQ(c.dds_deadline_misses, 3u);
}

// A missed deadline is "queued" when the loop thread waited on the run queue for at least half
// the gap (contention inside the OS), "timer late" when its wake-up beyond that wait took at
// least half, else neither (it ran or was blocked); unknown waits classify nothing.
TEST(PlantCoreRealtime, SplitsDeadlineMissesByWhatTookTheLoopThreadsTime) {
  PlantCoreOptions o = realtimeOptions();
  o.state_deadline_ns = 5'000'000;
  PlantCore core(o);
  core.statePublished(0, 1'000);
  // 12 ms gap, 7 ms of it on the run queue: 2 misses, queued.
  core.statePublished(12'000'000, 7'001'000, 7'200'000);
  // 7 ms gap, 0.1 ms queued, woke 5.1 ms late: 1 miss, timer late.
  core.statePublished(19'000'000, 7'101'000, 5'100'000);
  // 6 ms gap, nothing queued, woke on time: 1 miss, neither (the thread ran or was blocked).
  core.statePublished(25'000'000, 7'101'000, 50'000);
  // 11 ms, wait unknown: 2 misses, not classified; 7 ms after an unknown reading: the same.
  core.statePublished(36'000'000, -1, 9'000'000);
  core.statePublished(43'000'000, 9'000'000, 0);
  const Counters c = core.counters();
  EXPECT_EQ(c.deadline_misses, 7u);
  EXPECT_EQ(c.deadline_misses_queued, 2u);
  EXPECT_EQ(c.deadline_misses_timer_late, 1u);
  EXPECT_EQ(c.state_gap_max_ns, 12'000'000);
}

TEST(PlantCoreRealtime, WithoutADeadlineNothingIsWatched) {
  PlantCore core(realtimeOptions());  // state_deadline_ns = 0, as in lockstep
  core.statePublished(0);
  core.statePublished(1'000'000'000);
  EXPECT_EQ(core.counters().deadline_misses, 0u);
  EXPECT_EQ(core.counters().state_gap_max_ns, 0);
  PlantCoreOptions bad = realtimeOptions();
  bad.state_deadline_ns = -1;
  EXPECT_THROW(PlantCore{bad}, std::invalid_argument);
}

// At 3 kHz (333 333.3 ns) the ticks stay within 0.5 ns of k * period, however many there are:
// adding the rounded period each tick would be 0.33 ns short per tick (333 us after 1e6 ticks).
TEST(PeriodicSchedule, HasNoDriftForPeriodsThatAreNoWholeNumberOfNs) {
  const double period = 1e9 / 3000.0;
  PeriodicSchedule s(period, 1000);
  EXPECT_EQ(s.current(), 1000);
  for (uint64_t k = 1; k <= 3'000'000; ++k) {
    const int64_t t = s.next();
    if (k % 3000 == 0) {
      ASSERT_EQ(t, 1000 + static_cast<int64_t>(k / 3000) * 1'000'000'000) << "tick " << k;
    } else {
      ASSERT_LE(std::abs(static_cast<double>(t - 1000) - static_cast<double>(k) * period), 0.5)
          << "tick " << k;
    }
  }
  s.restartAt(5'000'000'000'000);
  EXPECT_EQ(s.current(), 5'000'000'000'000);
  EXPECT_EQ(s.next(), 5'000'000'333'333);
  EXPECT_THROW(PeriodicSchedule(0.0, 0), std::invalid_argument);
  EXPECT_THROW(PeriodicSchedule(std::nan(""), 0), std::invalid_argument);
}

TEST(PlantCoreWait, WakesWhenAnotherThreadDeliversTheAnswer) {
  PlantCore core(realtimeOptions());
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(core.waitForAnswer(start + std::chrono::milliseconds(20)));
  std::thread listener([&core] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    deliver(core, control(0));
  });
  EXPECT_TRUE(core.waitForAnswer(std::chrono::steady_clock::now() + std::chrono::seconds(10)));
  listener.join();
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

// The three threads of the service at once: a "listener" answering the newest state (sometimes
// twice, sometimes not at all), the loop stepping, a reporter draining the samples. Every
// control is classified exactly once and every answered cycle reported or counted as dropped.
TEST(PlantCoreThreads, ListenerLoopAndReporterKeepTheCountsConsistent) {
  PlantCoreOptions o = realtimeOptions(1000000);
  const uint64_t steps = 3000;
  o.steps = static_cast<long>(steps);
  // The constant open-loop torques spin the vehicle beyond the default angle bound.
  o.envelope.max_abs_angle_rad = 1e9;
  PlantCore core(o);
  std::atomic<uint64_t> published{0};
  std::atomic<bool> done{false};
  std::map<Verdict, uint64_t> verdicts;
  uint64_t delivered = 0;
  std::thread listener([&] {
    uint64_t last = UINT64_MAX;
    while (!done.load()) {
      const uint64_t s = published.load();
      if (s == last) {
        std::this_thread::yield();
        continue;
      }
      last = s;
      if (s % 7 == 3) continue;  // no answer
      const int copies = s % 5 == 1 ? 2 : 1;
      for (int i = 0; i < copies; ++i) {
        ++verdicts[deliver(core, control(s))];
        ++delivered;
      }
      if (s > 2 && s % 11 == 0) {  // an old state, answered again (duplicate) or for the first time
        ++verdicts[deliver(core, control(s - 2))];
        ++delivered;
      }
    }
  });
  uint64_t reported = 0;
  std::thread reporter([&] {
    while (!done.load()) {
      reported += core.takeReport().count;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  });
  for (uint64_t n = 0; n < steps; ++n) {
    core.waitForAnswer(std::chrono::steady_clock::now() + std::chrono::microseconds(300));
    core.step();
    published.store(core.state().seq);
  }
  core.finish();
  done.store(true);
  listener.join();
  reporter.join();
  reported += core.takeReport().count;

  const Counters c = core.counters();
  EXPECT_EQ(c.cycles, steps);
  EXPECT_EQ(c.controls_on_time + c.controls_missing, steps);
  EXPECT_EQ(c.controls_on_time, verdicts[Verdict::kOnTime]);
  EXPECT_EQ(c.controls_late, verdicts[Verdict::kLate]);
  EXPECT_EQ(c.controls_duplicate, verdicts[Verdict::kDuplicate]);
  EXPECT_EQ(verdicts[Verdict::kRejectedFuture] + verdicts[Verdict::kRejectedValue], 0u);
  uint64_t classified = 0;
  for (const auto& [v, count] : verdicts) classified += count;
  EXPECT_EQ(classified, delivered);
  EXPECT_GT(c.controls_duplicate, 0u);
  EXPECT_GT(c.controls_missing, steps / 10);
  EXPECT_EQ(reported + c.samples_dropped, c.controls_on_time + c.controls_late);
  EXPECT_EQ(core.latency().count, c.controls_on_time + c.controls_late);
}

// A lockstep run fed by the same controller gives exactly simulate()'s trajectory: same inputs,
// same actuate/step calls, same order, and the final state's answer in the last row.
TEST(PlantCoreLockstep, ReproducesSimulateBitForBit) {
  const model::QuadrotorParams params;
  for (const auto actuator : {model::ActuatorModel::kIdeal, model::ActuatorModel::kRotor}) {
    SCOPED_TRACE(actuator == model::ActuatorModel::kIdeal ? "ideal" : "rotor");
    const long steps = 300;
    const double dt = 1e-3;
    const model::State x0 = model::paperInitialState();
    control::ClassicSdre offline_law(params, control::SdreWeights{}, control::AltitudeConfig{});
    const model::Quadrotor plant(params, actuator);
    const sim::Trajectory expected = sim::simulate(plant, offline_law, x0, dt, steps);

    PlantCoreOptions o;
    o.vehicle_id = 1;
    o.params = params;
    o.actuator = actuator;
    o.dt_s = dt;
    o.x0 = x0;
    o.lockstep = true;
    o.steps = steps;
    PlantCore core(o);
    RowCollector rows;
    core.setTrajectorySink(&rows);
    control::ClassicSdre law(params, control::SdreWeights{}, control::AltitudeConfig{});
    auto answer = [&] {
      const control::ControlOutput out = law.compute(core.state().x);
      ControlSample c;
      c.vehicle_id = 1;
      c.state_seq = core.state().seq;
      c.u = {out.u(0), out.u(1), out.u(2), out.u(3)};
      c.controller = contract::kLawClassic;
      ASSERT_EQ(core.onControl(c, 0, 0).verdict, Verdict::kOnTime);
    };
    answer();
    while (core.state().seq < static_cast<uint64_t>(steps)) {
      core.step();
      EXPECT_TRUE(core.state().flags & contract::kStateLockstep);
      answer();
    }
    EXPECT_TRUE(core.finish());

    ASSERT_EQ(rows.rows.size(), expected.x.size());
    for (std::size_t k = 0; k < rows.rows.size(); ++k) {
      ASSERT_EQ(rows.rows[k].x, expected.x[k]) << "row " << k;
      ASSERT_EQ(rows.rows[k].u, expected.u[k]) << "row " << k;
      ASSERT_EQ(rows.rows[k].t, expected.t[k]) << "row " << k;
      ASSERT_EQ(rows.rows[k].answered_seq, static_cast<int64_t>(k));
    }
    const Counters c = core.counters();
    EXPECT_EQ(c.cycles, static_cast<uint64_t>(steps));
    EXPECT_EQ(c.controls_on_time, static_cast<uint64_t>(steps) + 1);  // the final one too
    EXPECT_EQ(c.controls_missing, 0u);
    EXPECT_EQ(c.failsafe_entries, 0u);
  }
}

// With a delay of d periods the core applies the answer to state n - d (state 0's for n < d):
// exactly simulate() with SimulateOptions::delay_periods = d, the final row included.
TEST(PlantCoreLockstep, DelayedRunReproducesTheDelayedSimulateBitForBit) {
  const model::QuadrotorParams params;
  for (const long d : {1L, 7L}) {
    SCOPED_TRACE("delay " + std::to_string(d));
    const long steps = 120;
    const double dt = 1e-3;
    const model::State x0 = model::paperInitialState();
    control::ClassicSdre offline_law(params, control::SdreWeights{}, control::AltitudeConfig{});
    const model::Quadrotor plant(params, model::ActuatorModel::kIdeal);
    sim::SimulateOptions so;
    so.delay_periods = d;
    const sim::Trajectory expected = sim::simulate(plant, offline_law, x0, dt, steps, so);

    PlantCoreOptions o;
    o.params = params;
    o.dt_s = dt;
    o.x0 = x0;
    o.lockstep = true;
    o.steps = steps;
    o.delay_periods = d;
    PlantCore core(o);
    RowCollector rows;
    core.setTrajectorySink(&rows);
    control::ClassicSdre law(params, control::SdreWeights{}, control::AltitudeConfig{});
    auto answer = [&] {
      const control::ControlOutput out = law.compute(core.state().x);
      ControlSample c;
      c.vehicle_id = 1;
      c.state_seq = core.state().seq;
      c.u = {out.u(0), out.u(1), out.u(2), out.u(3)};
      c.controller = contract::kLawClassic;
      ASSERT_EQ(core.onControl(c, 0, 0).verdict, Verdict::kOnTime);
    };
    answer();
    while (core.state().seq < static_cast<uint64_t>(steps)) {
      core.step();
      EXPECT_EQ(core.state().answered_seq, static_cast<uint64_t>(std::max<long>(
                                               0, static_cast<long>(core.state().seq) - 1 - d)));
      answer();
    }
    EXPECT_TRUE(core.finish());
    ASSERT_EQ(rows.rows.size(), expected.x.size());
    for (std::size_t k = 0; k < rows.rows.size(); ++k) {
      ASSERT_EQ(rows.rows[k].x, expected.x[k]) << "row " << k;
      ASSERT_EQ(rows.rows[k].u, expected.u[k]) << "row " << k;
      ASSERT_EQ(rows.rows[k].answered_seq, expected.answered[k]) << "row " << k;
      ASSERT_EQ(rows.rows[k].answered_seq, std::max<long>(0, static_cast<long>(k) - d));
    }
    EXPECT_EQ(core.counters().controls_missing, 0u);
  }
}

TEST(PlantCoreLockstep, RefusesADelayInRealTimeOrBeyondTheBound) {
  PlantCoreOptions o;
  o.delay_periods = 3;
  EXPECT_THROW(PlantCore{o}, std::invalid_argument);  // real time
  o.lockstep = true;
  o.delay_periods = sim::kMaxDelayPeriods + 1;
  EXPECT_THROW(PlantCore{o}, std::invalid_argument);
  o.delay_periods = -1;
  EXPECT_THROW(PlantCore{o}, std::invalid_argument);
}

TEST(TrajectoryWriter, WritesTheHeaderAndRoundTrippableRows) {
  const std::string path = ::testing::TempDir() + "plant_core_test_traj.csv";
  for (const uint64_t expected_rows : {uint64_t{2}, uint64_t{0}}) {
    SCOPED_TRACE(expected_rows == 0 ? "streamed" : "buffered");
    {
      TrajectoryWriter w(path, expected_rows);
      EXPECT_EQ(w.buffered(), expected_rows > 0);
      TrajectoryRow r;
      r.seq = 0;
      r.t = 0.0;
      r.x = model::paperInitialState();
      r.u = model::Input(4.905, 0.1, 1.0 / 3.0, -2e-9);
      r.answered_seq = 0;
      r.controller = contract::kLawClassic;
      w.append(r);
      r.seq = 1;
      r.t = 1e-3;
      r.answered_seq = -1;
      r.controller = kNoController;
      r.failsafe = true;
      w.append(r);
      w.append(r);  // one more than announced: still written
      w.close();
      EXPECT_EQ(w.rows(), 3u);
    }
    std::ifstream f(path);
    std::string header, line0, line1;
    std::getline(f, header);
    std::getline(f, line0);
    std::getline(f, line1);
    EXPECT_EQ(header,
              "seq,t,x1,x2,x3,x4,x5,x6,x7,x8,x9,x10,x11,x12,u1,u2,u3,u4,answered_seq,controller,"
              "failsafe");
    std::vector<std::string> cells;
    std::stringstream ss(line0);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    ASSERT_EQ(cells.size(), 21u);
    EXPECT_EQ(std::stod(cells[8]), model::paperInitialState()(6));  // x7, %.17g round-trips
    EXPECT_EQ(std::stod(cells[16]), 1.0 / 3.0);
    EXPECT_EQ(cells[18], "0");
    EXPECT_EQ(cells[19], "classic");
    EXPECT_EQ(cells[20], "0");
    EXPECT_NE(line1.find(",-1,none,1"), std::string::npos) << line1;
  }
  std::remove(path.c_str());
  EXPECT_THROW(TrajectoryWriter("/nonexistent-dir/x.csv", 0), std::runtime_error);
}

}  // namespace
}  // namespace quad::plant
