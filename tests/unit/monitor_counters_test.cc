// The monitor's counter list (services/monitor/counters.h): the field table covers every field
// once, += and - act on every field, and the plant's counters add up over plant restarts.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "services/monitor/counters.h"

namespace quad::monitor {
namespace {

// Field i set to (i + 1) * scale.
Counters numbered(uint64_t scale) {
  Counters c;
  uint64_t i = 1;
  for (const CounterField& f : kCounterFields) c.*f.member = scale * i++;
  return c;
}

TEST(MonitorCounters, TheFieldTableListsEveryFieldOnce) {
  // GIVEN the field table WHEN compared with the struct THEN it has one entry per uint64_t field,
  // each name once, spelled as the member
  EXPECT_EQ(kCounterCount * sizeof(uint64_t), sizeof(Counters));
  std::set<std::string> names;
  for (const CounterField& f : kCounterFields) names.insert(f.name);
  EXPECT_EQ(names.size(), kCounterCount);
  EXPECT_EQ(std::string(kCounterFields.front().name), "deadline_missed_state");
  EXPECT_EQ(std::string(kCounterFields.back().name), "swap_events");
  EXPECT_EQ(names.count("lost_states"), 1u);
  // AND every member is a different field
  Counters c = numbered(1);
  std::set<uint64_t> values;
  for (const CounterField& f : kCounterFields) values.insert(c.*f.member);
  EXPECT_EQ(values.size(), kCounterCount);
}

TEST(MonitorCounters, PlusEqualsAddsEveryField) {
  // GIVEN two counter sets with a different value in every field
  Counters a = numbered(1);
  const Counters b = numbered(100);
  // WHEN added
  a += b;
  // THEN every field is the sum
  uint64_t i = 1;
  for (const CounterField& f : kCounterFields) EXPECT_EQ(a.*f.member, 101 * i++) << f.name;
}

TEST(MonitorCounters, MinusSubtractsEveryFieldAndStopsAtZero) {
  // GIVEN a later snapshot, and one whose counters went down (an undetected restart)
  const Counters later = numbered(10);
  const Counters earlier = numbered(3);
  // WHEN subtracted both ways
  const Counters up = later - earlier;
  const Counters down = earlier - later;
  // THEN the increments, and zeros rather than wrapped values
  uint64_t i = 1;
  for (const CounterField& f : kCounterFields) {
    EXPECT_EQ(up.*f.member, 7 * i++) << f.name;
    EXPECT_EQ(down.*f.member, 0u) << f.name;
  }
}

TEST(MonitorCounters, TheCompositeCountsAddTheirParts) {
  // GIVEN one of each part WHEN summed THEN the composites count the parts they name
  Counters c;
  c.deadline_missed_state = 1;
  c.deadline_missed_control = 2;
  c.deadline_missed_outside_loop = 100;  // not a fault
  c.plant_deadline_misses = 4;
  c.controller_deadline_misses = 8;
  c.plant_dds_deadline_misses = 100;  // shown beside, not counted
  c.lost_states = 1;
  c.lost_controls = 2;
  c.stale_controls_monitor = 3;
  c.plant_controls_late = 4;
  c.duplicate_states = 1;
  c.duplicate_controls = 2;
  c.plant_controls_duplicate = 4;
  c.state_repeats_before_loop = 100;  // not counted
  EXPECT_EQ(c.deadlineMisses(), 15u);
  EXPECT_EQ(c.lostSamples(), 3u);
  EXPECT_EQ(c.staleControls(), 7u);
  EXPECT_EQ(c.duplicates(), 7u);
}

pb::PlantReportRecord plantReport(uint64_t index, uint64_t cycles, uint64_t misses) {
  pb::PlantReportRecord r;
  r.set_report_index(index);
  r.set_cycles(cycles);
  r.set_deadline_misses(misses);
  r.set_dds_deadline_misses(misses + 1);
  r.set_controls_late(misses + 2);
  r.set_failsafe_entries(misses + 3);
  r.set_controls_duplicate(misses + 4);
  r.set_samples_dropped(misses + 5);
  return r;
}

TEST(MonitorCounters, PlantTotalsAddUpOverPlantRestarts) {
  // GIVEN two reports of one plant run (cumulative) and one of a new run (index and cycles down)
  PlantTotals totals;
  Counters c;
  totals.update(plantReport(5, 1000, 2), c);
  totals.update(plantReport(6, 1100, 3), c);
  EXPECT_EQ(c.plant_deadline_misses, 3u);  // cumulative: the newest report counts
  totals.update(plantReport(0, 10, 1), c);
  // THEN every plant counter is the previous run's last report plus the running one
  EXPECT_EQ(c.plant_deadline_misses, 3u + 1u);
  EXPECT_EQ(c.plant_dds_deadline_misses, 4u + 2u);
  EXPECT_EQ(c.plant_controls_late, 5u + 3u);
  EXPECT_EQ(c.failsafe_entries, 6u + 4u);
  EXPECT_EQ(c.plant_controls_duplicate, 7u + 5u);
  EXPECT_EQ(c.plant_samples_dropped, 8u + 6u);
  // AND the monitor's own counters are untouched
  EXPECT_EQ(c.lost_states, 0u);
}

}  // namespace
}  // namespace quad::monitor
