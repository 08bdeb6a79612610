// The monitor's text reports (services/monitor/reports.h) from hand-filled vehicle figures: the
// window line, the key=value lines and the final table, byte for byte where scripts read them.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "services/monitor/reports.h"

namespace quad::monitor {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

constexpr int64_t kUs = 1000;
constexpr int kClassic = static_cast<int>(contract::kLawClassic);
constexpr int kModified = static_cast<int>(contract::kLawModified);

TEST(MonitorReports, AWindowLineWithoutVehiclesSaysNoSamples) {
  EXPECT_EQ(formatWindowLine(3, {}), "window 3: no samples;");
}

TEST(MonitorReports, TheWindowLineShowsTheWindowsFiguresAndCountersAsWindowOverTotal) {
  // GIVEN vehicle 4 with one classic solve of 10 us in the window and 3 lost states, 2 of them
  // before the window
  VehicleFigures v(4);
  v.record(kClassic, Figure::kSolveTime, 10 * kUs);
  v.counters.lost_states = 3;
  v.window_start.lost_states = 2;
  v.counters.swap_events = 1;
  // WHEN formatted
  const std::string line = formatWindowLine(7, {&v});
  // THEN the figure as count/p50/p90/p99/max [us] and the counters as window/total
  EXPECT_EQ(line,
            "window 7: v4 classic [n/p50/p90/p99/max us] solve 1/10.0/10.0/10.0/10.0; v4 counters "
            "window/total: deadline_misses 0/0 lost 1/3 stale 0/0 failsafe 0/0 dup 0/0 swaps "
            "1/1;");
}

TEST(MonitorReports, TheWindowLineMarksTheFiguresThatNeedSyncedClocks) {
  // GIVEN a one-way figure of the modified law
  VehicleFigures v(1);
  v.record(kModified, Figure::kStateOneWayMonitor, 50 * kUs);
  const std::string line = formatWindowLine(1, {&v});
  // THEN it is starred and the line ends with the note; the law without samples is left out
  EXPECT_THAT(line, HasSubstr(" v1 modified [n/p50/p90/p99/max us] state_ow_mon* 1/50.0/"));
  EXPECT_THAT(line, Not(HasSubstr("v1 classic")));
  EXPECT_THAT(line, HasSubstr("; (* one-way: needs synced clocks)"));
  EXPECT_THAT(line, Not(HasSubstr("\n")));
}

TEST(MonitorReports, KeyValuesMergeTheVehiclesPerLawAndSumTheCounters) {
  // GIVEN two vehicles with loop latencies under both laws and counters split by law
  VehicleFigures a(1);
  VehicleFigures b(2);
  a.record(kClassic, Figure::kLoopLatency, 100 * kUs);
  b.record(kClassic, Figure::kLoopLatency, 300 * kUs);
  b.record(kModified, Figure::kSolveTime, 25 * kUs);
  // one-way per direction: merged over both laws and both vehicles
  a.record(kClassic, Figure::kOneWayToController, 40 * kUs);
  b.record(kModified, Figure::kOneWayToController, 60 * kUs);
  b.record(kModified, Figure::kOneWayToPlant, 70 * kUs);
  a.counters.lost_states = 2;
  a.by_law[contract::kLawClassic].lost_states = 2;
  b.counters.plant_deadline_misses = 5;
  b.by_law[contract::kLawModified].plant_deadline_misses = 5;
  // WHEN formatted
  const std::string kv = formatKeyValues({&a, &b}, true, 99);
  // THEN the keys in order, latencies in [us] with one decimal
  EXPECT_EQ(kv,
            "loop_samples_classic=2\n"
            "loop_latency_p50_us_classic=100.0\n"
            "loop_latency_p99_us_classic=300.0\n"
            "loop_latency_max_us_classic=300.0\n"
            "solve_samples_classic=0\n"
            "solve_time_p50_us_classic=0.0\n"
            "solve_time_p99_us_classic=0.0\n"
            "loop_samples_modified=0\n"
            "loop_latency_p50_us_modified=0.0\n"
            "loop_latency_p99_us_modified=0.0\n"
            "loop_latency_max_us_modified=0.0\n"
            "solve_samples_modified=1\n"
            "solve_time_p50_us_modified=25.0\n"
            "solve_time_p99_us_modified=25.0\n"
            "one_way_to_controller_samples=2\n"
            "one_way_to_controller_p50_us=40.0\n"
            "one_way_to_controller_p99_us=60.0\n"
            "one_way_to_plant_samples=1\n"
            "one_way_to_plant_p50_us=70.0\n"
            "one_way_to_plant_p99_us=70.0\n"
            "deadline_misses=5\n"
            "lost_samples=2\n"
            "seq_jumps=0\n"
            "seq_regressions=0\n"
            "gaps_after_anomaly=0\n"
            "writers_heard=0\n"
            "writers_untracked=0\n"
            "stale_controls=0\n"
            "failsafe_entries=0\n"
            "duplicates=0\n"
            "loop_samples_dropped=0\n"
            "swap_events=0\n"
            "deadline_misses_classic=0\n"
            "lost_samples_classic=2\n"
            "stale_controls_classic=0\n"
            "deadline_misses_modified=5\n"
            "lost_samples_modified=0\n"
            "stale_controls_modified=0\n"
            "vehicles=2\n"
            "run_info=1\n"
            "records_written=99\n");
}

TEST(MonitorReports, TheFinalTableHasTheRunTheRowsTheCountersAndTheSwaps) {
  // GIVEN a RunInfo, one vehicle with a classic loop sample and an open swap
  RunSummary run;
  run.present = true;
  run.format_version = 2;
  run.domain_id = 5;
  run.hostname = "hostC";
  run.start_time_ns = 1'700'000'000'000'000'000;
  run.window_s = 0.5;
  VehicleFigures v(3);
  v.record(kClassic, Figure::kLoopLatency, 120 * kUs);
  v.counters.failsafe_entries = 1;
  std::vector<SwapSummary> swaps(1);
  swaps[0].vehicle_id = 3;
  swaps[0].from_controller = "classic";
  swaps[0].to_controller = "modified";
  swaps[0].since_seq = 40;
  swaps[0].law_generation = 1;
  const VehicleList vehicles = {&v};
  // WHEN formatted
  const std::string text =
      formatFinalSummary({run, RecordCounts{10, 9, 2, 1, 0}, 5, 0.25, swaps, vehicles});
  // THEN each part, and no '=' for key=value parsers of the same output
  EXPECT_THAT(text, HasSubstr("RunInfo: format 2, domain 5, host hostC, started "
                              "2023-11-14T22:13:20Z, window 0.5 s\n"));
  EXPECT_THAT(text, HasSubstr("records: state 10, control 9, status 2, plant_report 1, "
                              "deadline events 0 ("));
  EXPECT_THAT(text, HasSubstr("vehicle 3    classic   loop latency (plant steady clock)"));
  EXPECT_THAT(text, HasSubstr("control one-way @plant [needs synced clocks]"));
  EXPECT_THAT(text, Not(HasSubstr("vehicle 3    modified")));
  EXPECT_THAT(text, HasSubstr("  failsafe_entries  1 (plant)\n"));
  EXPECT_THAT(text, HasSubstr("of every 5-th cycle)"));
  EXPECT_THAT(text, HasSubstr("Swap events (transient over 0.25 s of simulated time;"));
  EXPECT_THAT(text, HasSubstr("  1. vehicle 3: classic -> modified, generation 1, from seq 40, "
                              "request 0\n     transient open: 0 s, 0 samples"));
  EXPECT_THAT(text, Not(HasSubstr("=")));
}

TEST(MonitorReports, TheFinalTableOfNothingSaysSo) {
  const RunSummary run;
  const std::vector<SwapSummary> swaps;
  const VehicleList vehicles;
  const std::string text = formatFinalSummary({run, RecordCounts{}, 1, 1.0, swaps, vehicles});
  EXPECT_THAT(text, HasSubstr("RunInfo: missing"));
  EXPECT_THAT(text, HasSubstr("  no samples\n"));
  EXPECT_THAT(text, HasSubstr("  no vehicle seen\n"));
  EXPECT_THAT(text, HasSubstr("  none\n"));
}

}  // namespace
}  // namespace quad::monitor
