// MonitorStats on synthetic run-log records: latency figures per vehicle and controller,
// counters, swap detection and transients, window lines, the replay property (derived records
// fed back change nothing) and no heap allocation per sample.
#include "services/monitor/monitor_stats.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "tests/unit/count_allocations.h"

namespace quad::monitor {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

constexpr int64_t kUs = 1000;
constexpr int64_t kT0 = 1'700'000'000'000'000'000;  // some Unix time [ns]

pb::Record state(uint32_t vehicle, uint64_t seq, double t, double phi = 0.0, double u2 = 0.0,
                 int64_t one_way_ns = 50 * kUs, uint32_t flags = 0) {
  pb::Record r;
  r.set_monitor_time_ns(kT0 + static_cast<int64_t>(seq) * 1000 * kUs);
  auto* s = r.mutable_state();
  s->set_vehicle_id(vehicle);
  s->set_seq(seq);
  s->set_sim_time_s(t);
  for (int i = 0; i < 12; ++i) s->add_x(i == 6 ? phi : 0.0);
  for (int i = 0; i < 4; ++i) s->add_u_applied(i == 1 ? u2 : 0.0);
  s->set_flags(flags);
  s->set_source_time_ns(r.monitor_time_ns() - one_way_ns);
  s->set_reception_time_ns(r.monitor_time_ns());
  return r;
}

pb::Record control(uint32_t vehicle, uint64_t state_seq, pb::ControllerType c,
                   int64_t solve_ns = 20 * kUs) {
  pb::Record r;
  r.set_monitor_time_ns(kT0 + static_cast<int64_t>(state_seq) * 1000 * kUs + 300 * kUs);
  auto* m = r.mutable_control();
  m->set_vehicle_id(vehicle);
  m->set_state_seq(state_seq);
  m->set_controller(c);
  m->set_solve_time_ns(solve_ns);
  m->set_state_source_time_ns(r.monitor_time_ns() - 200 * kUs);
  m->set_state_reception_time_ns(r.monitor_time_ns() - 170 * kUs);  // 30 us
  m->set_source_time_ns(r.monitor_time_ns() - 40 * kUs);
  m->set_reception_time_ns(r.monitor_time_ns());
  for (int i = 0; i < 4; ++i) m->add_u(0.0);
  return r;
}

pb::Record status(uint32_t vehicle, const std::string& controller, uint32_t generation,
                  uint64_t since, bool valid = true, uint64_t controls_published = 100,
                  double q = 1.0, double r_weight = 1.0, uint64_t request_id = 0) {
  pb::Record r;
  r.set_monitor_time_ns(kT0);
  auto* s = r.mutable_status();
  s->set_vehicle_id(vehicle);
  s->set_active_controller(controller);
  s->set_law_generation(generation);
  s->set_active_since_seq(since);
  s->set_active_since_valid(valid);
  for (int i = 0; i < 6; ++i) s->add_q_diag(q);
  for (int i = 0; i < 3; ++i) s->add_r_diag(r_weight);
  s->set_controls_published(controls_published);
  if (request_id != 0) {
    s->set_last_request_id(request_id);
    s->set_last_request_result(static_cast<uint32_t>(contract::RequestResult::kApplied));
  }
  return r;
}

pb::Record report(uint32_t vehicle, uint64_t index, uint64_t cycles) {
  pb::Record r;
  r.set_monitor_time_ns(kT0);
  auto* p = r.mutable_plant_report();
  p->set_vehicle_id(vehicle);
  p->set_report_index(index);
  p->set_cycles(cycles);
  return r;
}

pb::Record deadlineEvent(uint32_t vehicle, const char* kind, uint64_t count) {
  pb::Record r;
  r.set_monitor_time_ns(kT0);
  auto* e = r.mutable_event();
  e->set_vehicle_id(vehicle);
  e->set_kind(kind);
  e->set_count(count);
  return r;
}

std::vector<pb::Record> drain(MonitorStats& stats) {
  std::vector<pb::Record> out;
  stats.drainDerived([&out](const pb::Record& r) { out.push_back(r); });
  return out;
}

// GIVEN a plant report with the offset-corrected one-way delays of two cycles, one cycle
// without an estimate (-1) and one from a log written before the fields existed (absent)
// WHEN added THEN only the two measured cycles count, and the plant's offset estimate is kept.
TEST(MonitorStats, OneWayPerDirectionCountsOnlyMeasuredCycles) {
  MonitorStats stats;
  pb::Record r = report(1, 0, 4);
  auto* pr = r.mutable_plant_report();
  for (int i = 0; i < 2; ++i) {
    auto* s = pr->add_samples();
    s->set_one_way_to_controller_ns((60 + i) * kUs);
    s->set_one_way_to_plant_ns((70 + i) * kUs);
  }
  auto* none = pr->add_samples();
  none->set_one_way_to_controller_ns(-1);
  none->set_one_way_to_plant_ns(-1);
  pr->add_samples()->set_loop_latency_ns(100 * kUs);  // an old log's sample
  pr->set_clock_offset_valid(true);
  pr->set_clock_offset_ns(37e6);
  pr->set_clock_offset_bound_ns(25e3);
  stats.add(r);
  const auto to_controller = stats.total(1, 0, Figure::kOneWayToController);
  EXPECT_EQ(to_controller.count, 2u);
  EXPECT_EQ(to_controller.rejected_count, 0u);
  EXPECT_EQ(to_controller.min, 60 * kUs);
  EXPECT_EQ(stats.total(1, 0, Figure::kOneWayToPlant).max, 71 * kUs);
  const std::string kv = stats.keyValues(0);
  EXPECT_NE(kv.find("clock_offset_us=37000.000\n"), std::string::npos) << kv;
  EXPECT_NE(kv.find("clock_offset_bound_us=25.000\n"), std::string::npos) << kv;
  EXPECT_NE(kv.find("one_way_to_controller_samples=2\n"), std::string::npos) << kv;
}

TEST(MonitorStats, LoopLatencyIsKeptPerVehicleAndController) {
  // GIVEN a plant report of 100 classic cycles (101..200 us) and 10 modified ones (1 ms) for
  // vehicle 1, and one classic cycle of 7 us for vehicle 2
  MonitorStats stats;
  pb::Record r = report(1, 0, 110);
  for (int i = 1; i <= 100; ++i) {
    auto* s = r.mutable_plant_report()->add_samples();
    s->set_seq(static_cast<uint64_t>(i));
    s->set_loop_latency_ns((100 + i) * kUs);
    s->set_control_one_way_ns(10 * kUs);
    s->set_controller(pb::CLASSIC);
  }
  for (int i = 0; i < 10; ++i) {
    auto* s = r.mutable_plant_report()->add_samples();
    s->set_loop_latency_ns(1000 * kUs);
    s->set_controller(pb::MODIFIED);
  }
  stats.add(r);
  pb::Record r2 = report(2, 0, 1);
  r2.mutable_plant_report()->add_samples()->set_loop_latency_ns(7 * kUs);
  stats.add(r2);

  // THEN each vehicle x controller has its own exact-enough percentiles
  const auto classic = stats.total(1, 0, Figure::kLoopLatency);
  EXPECT_EQ(classic.count, 100u);
  EXPECT_NEAR(static_cast<double>(classic.p50), 150.0 * kUs, 0.2 * kUs);
  EXPECT_NEAR(static_cast<double>(classic.p99), 199.0 * kUs, 0.3 * kUs);
  EXPECT_EQ(classic.max, 200 * kUs);
  EXPECT_EQ(stats.total(1, 0, Figure::kControlOneWayPlant).count, 100u);
  const auto modified = stats.total(1, 1, Figure::kLoopLatency);
  EXPECT_EQ(modified.count, 10u);
  EXPECT_EQ(modified.max, 1000 * kUs);
  EXPECT_EQ(stats.total(2, 0, Figure::kLoopLatency).max, 7 * kUs);
  EXPECT_EQ(stats.vehicles(), (std::vector<uint32_t>{1, 2}));

  // AND the key=value lines merge the vehicles per controller
  const std::string kv = stats.keyValues(42);
  EXPECT_THAT(kv, HasSubstr("loop_samples_classic=101\n"));
  EXPECT_THAT(kv, HasSubstr("loop_latency_max_us_classic=200.0\n"));
  EXPECT_THAT(kv, HasSubstr("loop_latency_p50_us_modified=1000.0\n"));
  EXPECT_THAT(kv, HasSubstr("loop_latency_max_us_modified=1000.0\n"));
  EXPECT_THAT(kv, HasSubstr("records_written=42\n"));
  EXPECT_THAT(kv, HasSubstr("vehicles=2\n"));
  EXPECT_THAT(kv, HasSubstr("run_info=0\n"));
}

// GIVEN a bound of 3 vehicles, the configured vehicle 7 not yet seen
// WHEN samples of 10 other vehicle ids arrive, then vehicle 7's
// THEN only two foreign vehicles are tracked (one slot stays kept for vehicle 7), vehicle 7 is
// tracked when it comes, every sample of the others is refused and counted, each refused id
// derives one vehicle_refused event, and the summary says so.
TEST(MonitorStats, VehiclesBeyondTheBoundAreNotCreatedAndTheirSamplesCounted) {
  MonitorStatsOptions options;
  options.max_vehicles = 3;
  options.own_vehicle_id = 7;
  MonitorStats stats(options);
  uint64_t refused = 0;
  for (uint64_t seq = 0; seq < 5; ++seq) {
    for (uint32_t id = 100; id < 110; ++id) {
      uint32_t who = 0;
      for (const pb::Record& r :
           {state(id, seq, 0.001 * static_cast<double>(seq)), control(id, seq, pb::CLASSIC),
            status(id, "classic", 0, 0), report(id, seq, seq)}) {
        if (!stats.add(r, &who)) {
          ++refused;
          EXPECT_EQ(who, id);
        }
      }
    }
  }
  EXPECT_EQ(stats.vehicles(), (std::vector<uint32_t>{100, 101}));
  EXPECT_TRUE(stats.add(state(7, 0, 0.0)));
  EXPECT_EQ(stats.vehicles(), (std::vector<uint32_t>{7, 100, 101}));
  EXPECT_FALSE(stats.add(state(3, 0, 0.0)));  // full now

  EXPECT_EQ(refused, 5u * 8u * 4u);
  EXPECT_EQ(stats.vehiclesRefusedSamples(), refused + 1);
  EXPECT_EQ(stats.vehiclesRefused(), 9u);
  EXPECT_EQ(stats.recordsOf(pb::Record::kState), 2u * 5u + 1u);  // refused ones are not counted
  EXPECT_EQ(stats.counters(105).lost_states, 0u);
  int events = 0;
  stats.drainDerived([&](const pb::Record& r) {
    if (r.has_event() && r.event().kind() == "vehicle_refused") {
      ++events;
      EXPECT_THAT(r.event().detail(), HasSubstr("monitor.max_vehicles = 3"));
    }
  });
  EXPECT_EQ(events, 9);
  const std::string kv = stats.keyValues(0);
  EXPECT_THAT(kv, HasSubstr("vehicles=3\n"));
  EXPECT_THAT(kv, HasSubstr("max_vehicles=3\n"));
  EXPECT_THAT(kv, HasSubstr("vehicles_refused=9\n"));
  EXPECT_THAT(kv, HasSubstr("vehicles_refused_samples=" + std::to_string(refused + 1) + "\n"));
  EXPECT_THAT(stats.finalSummary(),
              HasSubstr("refused: 161 samples of 9 further vehicle ids, dropped "
                        "(monitor.max_vehicles = 3)"));
}

TEST(MonitorStats, RefusedIdsAreRememberedUpToABound) {
  MonitorStatsOptions options;
  options.max_vehicles = 1;
  MonitorStats stats(options);
  for (uint32_t id = 0; id < kMaxRefusedIdsTracked + 100; ++id) stats.add(state(id, 0, 0.0));
  EXPECT_EQ(stats.vehicles().size(), 1u);
  EXPECT_EQ(stats.vehiclesRefused(), kMaxRefusedIdsTracked);
  EXPECT_EQ(stats.vehiclesRefusedSamples(), kMaxRefusedIdsTracked + 99);
}

TEST(MonitorStats, RejectsAZeroVehicleBound) {
  MonitorStatsOptions options;
  options.max_vehicles = 0;
  EXPECT_THROW(MonitorStats{options}, std::invalid_argument);
}

TEST(MonitorStats, OneWayAndSolveTimesComeFromTheRecordTimestamps) {
  MonitorStats stats;
  stats.add(control(1, 0, pb::MODIFIED, 25 * kUs));
  stats.add(state(1, 1, 0.001, 0.0, 0.0, 50 * kUs));  // attributed to the newest control's law
  stats.add(state(1, 2, 0.002, 0.0, 0.0, -5 * kUs));  // receiver clock behind: not recorded

  EXPECT_EQ(stats.total(1, 1, Figure::kSolveTime).max, 25 * kUs);
  EXPECT_EQ(stats.total(1, 1, Figure::kStateOneWayController).max, 30 * kUs);
  EXPECT_EQ(stats.total(1, 1, Figure::kControlOneWayMonitor).max, 40 * kUs);
  const auto state_ow = stats.total(1, 1, Figure::kStateOneWayMonitor);
  EXPECT_EQ(state_ow.count, 1u);
  EXPECT_EQ(state_ow.max, 50 * kUs);
  EXPECT_EQ(state_ow.rejected_count, 1u);
  EXPECT_EQ(stats.total(1, 0, Figure::kStateOneWayMonitor).count, 0u);
  EXPECT_THAT(stats.keyValues(0), HasSubstr("solve_time_p50_us_modified=25.0\n"));
}

TEST(MonitorStats, LostSamplesAreTheMissingMultiplesOfEveryNthCycle) {
  // GIVEN every sample (N = 1): states 3, 4 and controls 2, 3 missing
  MonitorStats full;
  for (uint64_t seq : {0, 1, 2}) full.add(state(1, seq, 0.001 * static_cast<double>(seq)));
  for (uint64_t seq : {0, 1}) full.add(control(1, seq, pb::CLASSIC));
  for (uint64_t seq : {5, 5}) full.add(state(1, seq, 0.001 * static_cast<double>(seq)));
  full.add(control(1, 4, pb::CLASSIC));
  const Counters f = full.counters(1);
  EXPECT_EQ(f.lost_states, 2u);
  EXPECT_EQ(f.lost_controls, 2u);
  EXPECT_EQ(f.lostSamples(), 4u);
  EXPECT_EQ(f.duplicate_states, 1u);

  // GIVEN the cycles of every 10th seq: 0, 10, 20 received, 30 and 40 not, then 50; controls
  // 0, 10 then 40 (20 and 30 missing)
  MonitorStatsOptions every_10;
  every_10.every_nth_cycle = 10;
  MonitorStats sampled(every_10);
  for (uint64_t seq : {0, 10, 20, 50}) sampled.add(state(1, seq, 0.001 * static_cast<double>(seq)));
  for (uint64_t seq : {0, 10, 40}) sampled.add(control(1, seq, pb::CLASSIC));
  // THEN the 9 filtered seqs between two multiples are not lost; the missing multiples are
  const Counters s = sampled.counters(1);
  EXPECT_EQ(s.lost_states, 2u);
  EXPECT_EQ(s.lost_controls, 2u);
  EXPECT_EQ(s.lostSamples(), 4u);
}

TEST(MonitorStats, InitialStateRepeatsBeforeTheFirstControlAreNoDuplicates) {
  // GIVEN the plant republishing state 0 while it waits for the first control
  MonitorStats stats;
  for (int i = 0; i < 3; ++i) stats.add(state(1, 0, 0.0));
  stats.add(control(1, 0, pb::CLASSIC));
  stats.add(state(1, 1, 0.001));
  stats.add(state(1, 1, 0.001));  // a repeat once the loop runs (lockstep resend)
  stats.add(control(1, 1, pb::CLASSIC));
  stats.add(control(1, 1, pb::CLASSIC));
  const Counters c = stats.counters(1);
  EXPECT_EQ(c.state_repeats_before_loop, 2u);
  EXPECT_EQ(c.duplicate_states, 1u);
  EXPECT_EQ(c.duplicate_controls, 1u);
  EXPECT_EQ(c.duplicates(), 2u);
}

TEST(MonitorStats, AControlOlderThanTheNewestStateIsStale) {
  MonitorStats stats;
  stats.add(state(1, 10, 0.010));
  stats.add(control(1, 10, pb::CLASSIC));  // in time
  stats.add(state(1, 11, 0.011));
  stats.add(state(1, 12, 0.012));
  stats.add(control(1, 11, pb::CLASSIC));  // state 12 was already there
  pb::Record r = report(1, 0, 12);
  r.mutable_plant_report()->set_controls_late(3);
  stats.add(r);

  const Counters c = stats.counters(1);
  EXPECT_EQ(c.stale_controls_monitor, 1u);
  EXPECT_EQ(c.plant_controls_late, 3u);
  EXPECT_EQ(c.staleControls(), 4u);
  EXPECT_THAT(stats.keyValues(0), HasSubstr("stale_controls=4\n"));
}

TEST(MonitorStats, DeadlineMissesCountOnlyWhileTheLoopRuns) {
  MonitorStats stats;
  stats.add(state(1, 0, 0.0));
  stats.add(deadlineEvent(1, kEventDeadlineMissedState, 7));  // waiting for the first control
  stats.add(control(1, 0, pb::CLASSIC));
  stats.add(deadlineEvent(1, kEventDeadlineMissedState, 2));
  stats.add(deadlineEvent(1, kEventDeadlineMissedControl, 1));
  stats.add(deadlineEvent(1, "stale_controls", 5));  // derived kind: not a deadline miss
  stats.add(state(1, 1, 0.001, 0.0, 0.0, 50 * kUs, contract::kStateFinal));
  stats.add(deadlineEvent(1, kEventDeadlineMissedState, 3));  // after the end
  pb::Record r = report(1, 0, 2);
  r.mutable_plant_report()->set_deadline_misses(4);
  stats.add(r);

  const Counters c = stats.counters(1);
  EXPECT_EQ(c.deadline_missed_state, 2u);
  EXPECT_EQ(c.deadline_missed_control, 1u);
  EXPECT_EQ(c.deadline_missed_outside_loop, 10u);
  EXPECT_EQ(c.plant_deadline_misses, 4u);
  EXPECT_EQ(c.deadlineMisses(), 7u);
}

// Both writers' own counts add up over process restarts; Fast DDS's counts are shown beside
// them and not added to deadline_misses.
TEST(MonitorStats, WriterDeadlineMissesOfPlantAndControllerAddUpOverRestarts) {
  MonitorStats stats;
  pb::Record s1 = status(1, "classic", 0, 0, true, 100);
  s1.mutable_status()->set_deadline_misses(2);
  s1.mutable_status()->set_dds_deadline_misses(9);
  stats.add(s1);
  s1.mutable_status()->set_controls_published(200);
  s1.mutable_status()->set_deadline_misses(3);  // the same controller later: cumulative
  s1.mutable_status()->set_dds_deadline_misses(11);
  stats.add(s1);
  pb::Record s2 = status(1, "classic", 0, 0, true, 10);  // a new controller process
  s2.mutable_status()->set_deadline_misses(1);
  s2.mutable_status()->set_dds_deadline_misses(1);
  stats.add(s2);
  pb::Record r = report(1, 0, 2);
  r.mutable_plant_report()->set_deadline_misses(4);
  r.mutable_plant_report()->set_dds_deadline_misses(6);
  stats.add(r);

  const Counters c = stats.counters(1);
  EXPECT_EQ(c.controller_deadline_misses, 4u);
  EXPECT_EQ(c.controller_dds_deadline_misses, 12u);
  EXPECT_EQ(c.plant_deadline_misses, 4u);
  EXPECT_EQ(c.plant_dds_deadline_misses, 6u);
  EXPECT_EQ(c.deadlineMisses(), 8u);
  EXPECT_THAT(stats.keyValues(0), HasSubstr("deadline_misses=8\n"));
  EXPECT_THAT(stats.finalSummary(),
              HasSubstr("deadline_misses   8 (plant state writer 4, controller control writer 4,"));
  EXPECT_THAT(stats.finalSummary(), HasSubstr("Fast DDS's own count of the writers 6 / 12"));
}

TEST(MonitorStats, PlantCountersAddUpOverPlantRestarts) {
  MonitorStats stats;
  pb::Record a = report(1, 5, 1000);
  a.mutable_plant_report()->set_failsafe_entries(1);
  a.mutable_plant_report()->set_controls_duplicate(2);
  stats.add(a);
  a.mutable_plant_report()->set_report_index(6);
  a.mutable_plant_report()->set_cycles(1100);
  a.mutable_plant_report()->set_failsafe_entries(2);
  stats.add(a);
  pb::Record b = report(1, 0, 10);  // a new plant run
  b.mutable_plant_report()->set_failsafe_entries(1);
  stats.add(b);

  EXPECT_EQ(stats.counters(1).failsafe_entries, 3u);
  EXPECT_EQ(stats.counters(1).duplicates(), 2u);
}

// GIVEN classic answering with one state lost and then, after a swap, modified answering with
// two lost and a plant report of 3 writer misses WHEN split by law THEN each law gets the counts
// of its own time, and the parts add up to the vehicle's counters.
TEST(MonitorStats, CountersAreSplitByTheLawActiveWhenTheyWereCounted) {
  MonitorStats stats;
  stats.add(status(1, "classic", 0, 0, true, 1));
  for (uint64_t seq : {0, 1, 3, 4}) {  // state 2 lost
    stats.add(state(1, seq, 0.001 * static_cast<double>(seq)));
    stats.add(control(1, seq, pb::CLASSIC));
  }
  stats.add(status(1, "modified", 1, 5, true, 5));
  for (uint64_t seq : {5, 8, 9}) {  // states 6 and 7 lost
    stats.add(state(1, seq, 0.001 * static_cast<double>(seq)));
    stats.add(control(1, seq, pb::MODIFIED));
  }
  pb::Record r = report(1, 0, 10);
  r.mutable_plant_report()->set_deadline_misses(3);
  stats.add(r);

  const Counters classic = stats.countersOfLaw(1, 0);
  const Counters modified = stats.countersOfLaw(1, 1);
  EXPECT_EQ(classic.lost_states, 1u);
  EXPECT_EQ(modified.lost_states, 2u);
  EXPECT_EQ(classic.deadlineMisses(), 0u);
  EXPECT_EQ(modified.deadlineMisses(), 3u);
  EXPECT_EQ(classic.swap_events, 0u);
  EXPECT_EQ(modified.swap_events, 1u);
  Counters sum = classic;
  sum += modified;
  const Counters all = stats.counters(1);
  EXPECT_EQ(sum.lostSamples(), all.lostSamples());
  EXPECT_EQ(sum.deadlineMisses(), all.deadlineMisses());
  EXPECT_EQ(sum.swap_events, all.swap_events);
  const std::string kv = stats.keyValues(0);
  EXPECT_THAT(kv, HasSubstr("lost_samples_classic=2\n"));  // the state and its control
  EXPECT_THAT(kv, HasSubstr("lost_samples_modified=4\n"));
  EXPECT_THAT(kv, HasSubstr("deadline_misses_modified=3\n"));
  EXPECT_THAT(stats.finalSummary(),
              HasSubstr("while modified   deadline_misses 3, lost_samples 4"));
}

TEST(MonitorStats, DroppedLoopSamplesOfThePlantAreShown) {
  MonitorStats stats;
  pb::Record a = report(1, 5, 1000);
  a.mutable_plant_report()->set_samples_dropped(7);
  stats.add(a);
  pb::Record b = report(1, 0, 10);  // a new plant run
  b.mutable_plant_report()->set_samples_dropped(2);
  stats.add(b);
  EXPECT_EQ(stats.counters(1).plant_samples_dropped, 9u);
  EXPECT_THAT(stats.keyValues(0), HasSubstr("loop_samples_dropped=9\n"));
  EXPECT_THAT(stats.finalSummary(), HasSubstr("loop_samples_dropped 9 (plant:"));
}

TEST(MonitorStats, RepeatedStatusesAndControllerRestartsAreNoSwap) {
  MonitorStats stats;
  stats.add(status(1, "classic", 0, 0, false, 0));  // not answered yet
  stats.add(status(1, "classic", 0, 0, true, 10));  // first answer: same law
  stats.add(status(1, "classic", 0, 0, true, 20));  // heartbeat
  stats.add(status(1, "classic", 0, 0, true, 5));   // controller restarted: new baseline
  EXPECT_EQ(stats.counters(1).swap_events, 0u);
  // A new since_seq of the same law and generation (the law was re-applied) is a swap by the
  // (active_controller, law_generation, active_since_seq) rule.
  stats.add(status(1, "classic", 0, 3, true, 6));
  EXPECT_EQ(stats.counters(1).swap_events, 1u);
  ASSERT_EQ(stats.swaps().size(), 1u);
  EXPECT_EQ(stats.swaps()[0].from_controller, "classic");
  EXPECT_EQ(stats.swaps()[0].since_seq, 3u);
}

// A transient of 10 ms at dt = 1 ms with phi = 0.1 rad, u2 = 0.5 N m throughout, Q = 2 I,
// R = 4 I: stage = 2 * 0.01 + 4 * 0.25 = 1.02 over 10 intervals of 1 ms: cost = 0.0102.
TEST(MonitorStats, SwapStartsATransientMeasuredFromSinceSeq) {
  MonitorStatsOptions options;
  options.transient_s = 0.010;
  MonitorStats stats(options);
  stats.add(status(1, "classic", 0, 0, true, 1));
  // GIVEN states 0..104 of which 100..104 were answered by the new law before its status came
  for (uint64_t seq = 0; seq <= 104; ++seq) {
    const bool after = seq >= 100;
    stats.add(
        state(1, seq, 0.001 * static_cast<double>(seq), after ? 0.1 : 0.3, after ? 0.5 : 9.0));
  }
  // WHEN the status announces modified from seq 100 (weights Q = 2 I, R = 4 I, request 7)
  stats.add(status(1, "modified", 1, 100, true, 105, 2.0, 4.0, 7));
  std::vector<pb::Record> derived = drain(stats);
  ASSERT_EQ(derived.size(), 1u);
  ASSERT_TRUE(derived[0].has_swap());
  EXPECT_EQ(derived[0].swap().from_controller(), "classic");
  EXPECT_EQ(derived[0].swap().to_controller(), "modified");
  EXPECT_EQ(derived[0].swap().since_seq(), 100u);
  EXPECT_EQ(derived[0].swap().law_generation(), 1u);
  EXPECT_EQ(derived[0].swap().request_id(), 7u);
  // AND the states continue up to and past the end of the transient
  for (uint64_t seq = 105; seq <= 115; ++seq) {
    stats.add(state(1, seq, 0.001 * static_cast<double>(seq), 0.1, 0.5));
  }

  // THEN one complete TransientRecord with the cost of the 11 samples t = 0.100 .. 0.110
  derived = drain(stats);
  ASSERT_EQ(derived.size(), 1u);
  ASSERT_TRUE(derived[0].has_transient());
  const auto& t = derived[0].transient();
  EXPECT_EQ(t.vehicle_id(), 1u);
  EXPECT_EQ(t.controller(), "modified");
  EXPECT_EQ(t.since_seq(), 100u);
  EXPECT_EQ(t.samples(), 11u);
  EXPECT_NEAR(t.duration_s(), 0.010, 1e-12);
  EXPECT_NEAR(t.cost(), 0.0102, 1e-12);
  EXPECT_DOUBLE_EQ(t.peak_attitude_deviation_rad(), 0.1);
  ASSERT_EQ(stats.swaps().size(), 1u);
  EXPECT_TRUE(stats.swaps()[0].complete);
  EXPECT_DOUBLE_EQ(stats.swaps()[0].peak_state_inf, 0.1);
  EXPECT_EQ(stats.counters(1).swap_events, 1u);
  EXPECT_THAT(stats.finalSummary(), HasSubstr("classic -> modified"));
  EXPECT_THAT(stats.finalSummary(), HasSubstr("transient complete"));
  stats.finish();
  EXPECT_TRUE(drain(stats).empty());  // nothing left open
}

TEST(MonitorStats, AnUnfinishedTransientIsReportedPartialAtTheEnd) {
  MonitorStats stats;  // transient_s = 1 s
  stats.add(status(1, "classic", 0, 0));
  stats.add(status(1, "modified", 0, 10));
  for (uint64_t seq = 10; seq < 20; ++seq) {
    stats.add(state(1, seq, 0.001 * static_cast<double>(seq), -0.2));
  }
  drain(stats);
  stats.finish();
  const std::vector<pb::Record> derived = drain(stats);
  ASSERT_EQ(derived.size(), 2u);
  ASSERT_TRUE(derived[0].has_transient());
  EXPECT_EQ(derived[0].transient().samples(), 10u);
  EXPECT_DOUBLE_EQ(derived[0].transient().peak_attitude_deviation_rad(), 0.2);
  ASSERT_TRUE(derived[1].has_event());
  EXPECT_EQ(derived[1].event().kind(), "transient_partial");
  EXPECT_FALSE(stats.swaps()[0].complete);
  EXPECT_THAT(stats.finalSummary(), HasSubstr("transient partial"));
}

TEST(MonitorStats, ANewSwapCutsTheRunningTransientShort) {
  MonitorStats stats;
  stats.add(status(1, "classic", 0, 0));
  stats.add(status(1, "modified", 0, 10));
  stats.add(state(1, 10, 0.010));
  stats.add(status(1, "classic", 0, 11));
  ASSERT_EQ(stats.swaps().size(), 2u);
  EXPECT_FALSE(stats.swaps()[0].complete);
  EXPECT_TRUE(stats.swaps()[0].transient_done);
  EXPECT_EQ(stats.swaps()[1].from_controller, "modified");
  EXPECT_EQ(stats.counters(1).swap_events, 2u);
}

TEST(MonitorStats, WindowLineIsOneLineAndResetsOnlyTheWindow) {
  MonitorStats stats;
  for (uint64_t seq = 0; seq < 10; ++seq) {
    stats.add(state(1, seq, 0.001 * static_cast<double>(seq)));
    stats.add(control(1, seq, pb::CLASSIC, static_cast<int64_t>(seq + 1) * kUs));
  }
  stats.add(state(1, 12, 0.012));  // 2 lost
  const std::string line = stats.windowLine();
  EXPECT_THAT(line, Not(HasSubstr("\n")));
  EXPECT_THAT(line, HasSubstr("v1 classic"));
  EXPECT_THAT(line, HasSubstr("solve 10/5.0/9.0/10.0/10.0"));
  EXPECT_THAT(line, HasSubstr("state_ow_mon*"));
  EXPECT_THAT(line, HasSubstr("needs synced clocks"));
  EXPECT_THAT(line, HasSubstr("lost 2/2"));
  // The window histograms restart empty; the totals keep everything.
  EXPECT_EQ(stats.window(1, 0, Figure::kSolveTime).count, 0u);
  EXPECT_EQ(stats.total(1, 0, Figure::kSolveTime).count, 10u);
  const std::vector<pb::Record> derived = drain(stats);
  ASSERT_EQ(derived.size(), 1u);
  EXPECT_EQ(derived[0].event().kind(), "lost_states");
  EXPECT_EQ(derived[0].event().count(), 2u);
  EXPECT_THAT(stats.windowLine(), HasSubstr("lost 0/2"));
}

TEST(MonitorStats, FinalSummaryLabelsTheOneWayFigures) {
  MonitorStats stats;
  pb::Record info;
  info.mutable_run_info()->set_format_version(1);
  info.mutable_run_info()->set_domain_id(97);
  info.mutable_run_info()->set_hostname("hostA");
  stats.add(info);
  stats.add(control(3, 0, pb::CLASSIC));
  const std::string text = stats.finalSummary();
  EXPECT_THAT(text, HasSubstr("RunInfo: format 1, domain 97, host hostA"));
  EXPECT_THAT(text, HasSubstr("state one-way @controller [needs synced clocks]"));
  EXPECT_THAT(text, HasSubstr("control one-way @monitor [needs synced clocks]"));
  EXPECT_THAT(text, HasSubstr("solve time (controller steady clock)"));
  EXPECT_THAT(text, Not(HasSubstr("loop latency (plant steady clock) [needs")));
  EXPECT_THAT(text, Not(HasSubstr("=")));  // key=value parsers of stdout skip the table
  EXPECT_THAT(stats.keyValues(0), HasSubstr("run_info=1\n"));
}

// The offline summary replays the log, in which the live monitor's derived records follow the
// records that caused them: feeding them back must give the same summary.
TEST(MonitorStats, ReplayingTheLoggedRecordsGivesTheLiveSummary) {
  MonitorStatsOptions options;
  options.transient_s = 0.005;
  MonitorStats live(options);
  std::vector<pb::Record> log;
  auto handle = [&](const pb::Record& r) {
    log.push_back(r);
    live.add(r);
    live.drainDerived([&log](const pb::Record& d) { log.push_back(d); });
  };
  handle(status(1, "classic", 0, 0));
  for (uint64_t seq = 0; seq < 40; ++seq) {
    if (seq == 20) handle(status(1, "modified", 0, 18));
    if (seq != 7) handle(state(1, seq, 0.001 * static_cast<double>(seq), 0.01, 0.1));
    handle(control(1, seq, seq >= 18 ? pb::MODIFIED : pb::CLASSIC));
    if (seq == 30) handle(status(1, "classic", 1, 31));
    if (seq == 37) handle(status(1, "modified", 1, 38));  // still open at the end: partial
  }
  live.windowLine();
  live.drainDerived([&log](const pb::Record& d) { log.push_back(d); });
  live.finish();
  live.drainDerived([&log](const pb::Record& d) { log.push_back(d); });

  MonitorStats replay(options);
  for (const auto& r : log) replay.add(r);
  replay.finish();
  EXPECT_EQ(replay.finalSummary(), live.finalSummary());
  EXPECT_EQ(replay.keyValues(1), live.keyValues(1));
  EXPECT_EQ(replay.counters(1).swap_events, 3u);
  ASSERT_EQ(replay.swaps().size(), 3u);
  EXPECT_TRUE(replay.swaps()[0].complete);
  EXPECT_TRUE(replay.swaps()[1].complete);
  EXPECT_FALSE(replay.swaps()[2].complete);
  EXPECT_EQ(replay.swaps()[2].samples, 2u);
  EXPECT_EQ(replay.counters(1).lost_states, 1u);
}

TEST(MonitorStats, SamplesDoNotAllocateOnceTheVehicleExists) {
#if !QUAD_TEST_COUNTS_ALLOCATIONS
  GTEST_SKIP() << "allocation counting is disabled under sanitizers";
#else
  MonitorStats stats;
  std::vector<pb::Record> records;
  for (uint64_t seq = 0; seq < 2000; ++seq) {
    records.push_back(state(1, seq, 0.001 * static_cast<double>(seq)));
    records.push_back(control(1, seq, seq % 2 ? pb::MODIFIED : pb::CLASSIC));
  }
  pb::Record r = report(1, 0, 2000);
  for (int i = 0; i < 512; ++i) r.mutable_plant_report()->add_samples()->set_loop_latency_ns(i);
  records.push_back(r);
  records.push_back(status(1, "classic", 0, 0));
  stats.add(records[0]);  // creates vehicle 1 (histograms, state ring)
  const long before = quad::test::allocations();
  for (std::size_t i = 1; i < records.size(); ++i) stats.add(records[i]);
  EXPECT_EQ(quad::test::allocations() - before, 0);
  EXPECT_EQ(stats.total(1, 0, Figure::kSolveTime).count, 1000u);
#endif
}

TEST(MonitorStats, RejectsInvalidOptions) {
  MonitorStatsOptions bad;
  bad.transient_s = 0.0;
  EXPECT_THROW(MonitorStats{bad}, std::invalid_argument);
  bad.transient_s = 1.0;
  bad.every_nth_cycle = 0;
  EXPECT_THROW(MonitorStats{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace quad::monitor
