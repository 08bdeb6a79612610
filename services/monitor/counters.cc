#include "services/monitor/counters.h"

namespace quad::monitor {

void PlantTotals::Snapshot::add(const Snapshot& o) {
  deadline_misses += o.deadline_misses;
  dds_deadline_misses += o.dds_deadline_misses;
  controls_late += o.controls_late;
  failsafe_entries += o.failsafe_entries;
  controls_duplicate += o.controls_duplicate;
  samples_dropped += o.samples_dropped;
}

void PlantTotals::update(const pb::PlantReportRecord& r, Counters& counters) {
  const Snapshot now{r.report_index(),        r.cycles(),         r.deadline_misses(),
                     r.dds_deadline_misses(), r.controls_late(),  r.failsafe_entries(),
                     r.controls_duplicate(),  r.samples_dropped()};
  // Counters that go down belong to a new plant run: keep the previous run's totals.
  if (have_report_ && (now.report_index < last_.report_index || now.cycles < last_.cycles)) {
    base_.add(last_);
  }
  have_report_ = true;
  last_ = now;
  Snapshot sum = base_;
  sum.add(now);
  counters.plant_deadline_misses = sum.deadline_misses;
  counters.plant_dds_deadline_misses = sum.dds_deadline_misses;
  counters.plant_controls_late = sum.controls_late;
  counters.failsafe_entries = sum.failsafe_entries;
  counters.plant_controls_duplicate = sum.controls_duplicate;
  counters.plant_samples_dropped = sum.samples_dropped;
}

}  // namespace quad::monitor
