// Swaps and transients of one vehicle (services/monitor/swap_tracker.h): swap detection from the
// controller's statuses, the ring of recent states, the transient's cost, peaks and end, and the
// derived records.
#include "services/monitor/swap_tracker.h"

#include <gtest/gtest.h>

#include <string>

#include "services/contract/codes.h"

namespace quad::monitor {
namespace {

pb::StatusRecord status(const std::string& law, uint32_t generation, uint64_t since, bool valid,
                        uint64_t controls_published, uint64_t misses = 0) {
  pb::StatusRecord s;
  s.set_active_controller(law);
  s.set_law_generation(generation);
  s.set_active_since_seq(since);
  s.set_active_since_valid(valid);
  s.set_controls_published(controls_published);
  s.set_deadline_misses(misses);
  s.set_dds_deadline_misses(2 * misses);
  return s;
}

StateSample sample(uint64_t seq, double t, double phi, double theta_dot, double u2) {
  StateSample st;
  st.seq = seq;
  st.t = t;
  st.x[0] = phi;
  st.x[3] = theta_dot;
  st.u[0] = u2;
  return st;
}

TEST(MonitorSwapTracker, TheFirstAnsweredStatusOfAnotherLawIsASwap) {
  // GIVEN a status not yet answered (since not valid) of classic
  StatusTracker tracker;
  Counters c;
  std::string from;
  EXPECT_FALSE(tracker.update(status("classic", 0, 0, false, 0), c, from));
  // WHEN the first valid status names modified THEN it is a swap from classic
  EXPECT_TRUE(tracker.update(status("modified", 1, 10, true, 10), c, from));
  EXPECT_EQ(from, "classic");
  // AND a heartbeat of the same law is none
  EXPECT_FALSE(tracker.update(status("modified", 1, 10, true, 20), c, from));
  // AND a new since_seq of the same law and generation (the law re-applied) is one
  from.clear();
  EXPECT_TRUE(tracker.update(status("modified", 1, 30, true, 30), c, from));
  EXPECT_EQ(from, "modified");
}

TEST(MonitorSwapTracker, AControllerRestartIsABaselineNotASwap) {
  StatusTracker tracker;
  Counters c;
  std::string from;
  tracker.update(status("classic", 0, 0, true, 100, 3), c, from);
  EXPECT_EQ(c.controller_deadline_misses, 3u);
  // WHEN a new controller process (fewer controls published) starts with another law
  EXPECT_FALSE(tracker.update(status("modified", 0, 0, true, 5, 1), c, from));
  // THEN its deadline misses add to the previous process's
  EXPECT_EQ(c.controller_deadline_misses, 4u);
  EXPECT_EQ(c.controller_dds_deadline_misses, 8u);
  EXPECT_TRUE(from.empty());
}

TEST(MonitorSwapTracker, TheStateRingKeepsTheNewestStatesOldestFirst) {
  // GIVEN more states than the ring holds
  StateRing ring;
  for (uint64_t seq = 0; seq < StateRing::kCapacity + 3; ++seq) ring.push().seq = seq;
  // THEN it holds the newest kCapacity, oldest first
  ASSERT_EQ(ring.size(), StateRing::kCapacity);
  EXPECT_EQ(ring.at(0).seq, 3u);
  EXPECT_EQ(ring.at(StateRing::kCapacity - 1).seq, StateRing::kCapacity + 2);
  // AND clear() empties it
  ring.clear();
  EXPECT_EQ(ring.size(), 0u);
  ring.push().seq = 99;
  EXPECT_EQ(ring.at(0).seq, 99u);
}

TEST(MonitorSwapTracker, FillSampleTakesTheAttitudeStatesAndTheTorques) {
  pb::StateRecord s;
  s.set_seq(7);
  s.set_sim_time_s(0.5);
  for (int i = 0; i < 12; ++i) s.add_x(static_cast<double>(i));
  for (int i = 0; i < 4; ++i) s.add_u_applied(10.0 + i);
  StateSample st;
  fillSample(s, st);
  EXPECT_EQ(st.seq, 7u);
  EXPECT_DOUBLE_EQ(st.t, 0.5);
  EXPECT_DOUBLE_EQ(st.x[0], 6.0);
  EXPECT_DOUBLE_EQ(st.x[5], 11.0);
  EXPECT_DOUBLE_EQ(st.u[0], 11.0);
  EXPECT_DOUBLE_EQ(st.u[2], 13.0);
  // AND a state without the full vectors gives zeros
  fillSample(pb::StateRecord{}, st);
  EXPECT_DOUBLE_EQ(st.x[0], 0.0);
  EXPECT_DOUBLE_EQ(st.u[0], 0.0);
}

// Q = 2 I, R = 4 I, phi = 0.1 [rad], thetadot = -0.3 [rad/s], u2 = 0.5 [N m]:
// stage = 2 * (0.01 + 0.09) + 4 * 0.25 = 1.2, over 10 intervals of 1 ms: cost = 0.012.
TEST(MonitorSwapTracker, TheTransientIntegratesTheStageCostOverTransientS) {
  pb::StatusRecord weights;
  for (int i = 0; i < 6; ++i) weights.add_q_diag(2.0);
  for (int i = 0; i < 3; ++i) weights.add_r_diag(4.0);
  TransientMeter meter(0.010);
  SwapSummary sw;
  sw.since_seq = 100;
  meter.start(0, weights);
  ASSERT_TRUE(meter.open());
  // GIVEN a state before since_seq THEN it is skipped
  EXPECT_FALSE(meter.feed(sample(99, 0.099, 5.0, 0.0, 5.0), sw));
  EXPECT_EQ(sw.samples, 0u);
  // WHEN 11 states 1 ms apart cover the 10 ms
  bool over = false;
  for (uint64_t k = 0; k <= 10 && !over; ++k) {
    over = meter.feed(sample(100 + k, 0.100 + 0.001 * static_cast<double>(k), 0.1, -0.3, 0.5), sw);
    // AND a repeated state is skipped
    if (!over) {
      EXPECT_FALSE(meter.feed(sample(100 + k, 0.2, 9.0, 9.0, 9.0), sw));
    }
  }
  // THEN the last one ends it, with the cost of the 10 intervals and the peaks
  EXPECT_TRUE(over);
  EXPECT_EQ(sw.samples, 11u);
  EXPECT_NEAR(sw.duration_s, 0.010, 1e-12);
  EXPECT_NEAR(sw.cost, 0.012, 1e-12);
  EXPECT_DOUBLE_EQ(sw.peak_attitude_deviation_rad, 0.1);  // the rate is no angle
  EXPECT_DOUBLE_EQ(sw.peak_state_inf, 0.3);
  meter.close(sw, true);
  EXPECT_FALSE(meter.open());
  EXPECT_TRUE(sw.complete);
  EXPECT_TRUE(sw.transient_done);
}

TEST(MonitorSwapTracker, ASparseStateBeyondTheWindowEndsTheTransientWithoutBeingAdded) {
  TransientMeter meter(0.010);
  SwapSummary sw;
  meter.start(3, pb::StatusRecord{});  // no weights: identity
  EXPECT_EQ(meter.swapIndex(), 3u);
  EXPECT_FALSE(meter.feed(sample(0, 1.000, 0.2, 0.0, 0.0), sw));
  EXPECT_FALSE(meter.feed(sample(10, 1.005, 0.2, 0.0, 0.0), sw));
  // WHEN the next state lies past t0 + transient_s
  EXPECT_TRUE(meter.feed(sample(20, 1.020, 7.0, 0.0, 0.0), sw));
  // THEN the transient covers only the samples inside
  EXPECT_EQ(sw.samples, 2u);
  EXPECT_NEAR(sw.duration_s, 0.005, 1e-12);
  EXPECT_NEAR(sw.cost, 0.04 * 0.005, 1e-12);
  EXPECT_DOUBLE_EQ(sw.peak_attitude_deviation_rad, 0.2);
}

TEST(MonitorSwapTracker, TheDerivedRecordsCarryTheSwapAndAPartialTransientSaysSo) {
  SwapSummary sw;
  sw.vehicle_id = 2;
  sw.from_controller = "classic";
  sw.to_controller = "modified";
  sw.since_seq = 40;
  sw.law_generation = 3;
  sw.request_id = 9;
  sw.duration_s = 0.25;
  sw.cost = 1.5;
  sw.samples = 250;
  const pb::Record swap = swapRecord(sw, 123);
  EXPECT_EQ(swap.monitor_time_ns(), 123);
  ASSERT_TRUE(swap.has_swap());
  EXPECT_EQ(swap.swap().from_controller(), "classic");
  EXPECT_EQ(swap.swap().request_id(), 9u);
  const pb::Record transient = transientRecord(sw, 124);
  ASSERT_TRUE(transient.has_transient());
  EXPECT_EQ(transient.transient().controller(), "modified");
  EXPECT_EQ(transient.transient().samples(), 250u);
  const pb::Record partial = partialTransientEvent(sw, 1.0, 125);
  ASSERT_TRUE(partial.has_event());
  EXPECT_EQ(partial.event().kind(), "transient_partial");
  EXPECT_EQ(partial.event().detail(),
            "transient of modified from seq 40 covers 0.25 s of 1 s (250 samples)");
}

}  // namespace
}  // namespace quad::monitor
