#pragma once

// The monitor's per-vehicle counters. QUAD_MONITOR_COUNTERS is the one list of them: it declares
// the members of Counters and drives kCounterFields, +=, - and everything that walks the fields,
// so adding a counter is one line there.

#include <array>
#include <cstddef>
#include <cstdint>

#include "common/runlog/runlog.pb.h"

namespace quad::monitor {

namespace pb = quad::runlog::pb;

// "plant_*" are the plant's cumulative PlantReport counters and "controller_*" the controller's
// ControllerStatus ones (each summed over process restarts); the others are the monitor's own.
// The writer deadlines are counted by the writing process on its own steady clock; the "*_dds_*"
// pair is Fast DDS's count of the same deadlines, which is off both ways (see
// services/runtime/deadline_counter.h), so it is shown beside the others, not in
// deadlineMisses().
#define QUAD_MONITOR_COUNTERS(X)                                                             \
  X(deadline_missed_state)   /* monitor's state reader, while the loop ran */                \
  X(deadline_missed_control) /* monitor's control reader, while the loop ran */              \
  /* monitor deadline misses before the first control or after the final state (not a fault: \
     the loop was not running) */                                                            \
  X(deadline_missed_outside_loop)                                                            \
  X(plant_deadline_misses)          /* the plant's state writer */                           \
  X(controller_deadline_misses)     /* the controller's control writer */                    \
  X(plant_dds_deadline_misses)      /* Fast DDS's count of the state writer */               \
  X(controller_dds_deadline_misses) /* Fast DDS's count of the control writer */             \
  /* states that should have come (seq a multiple of every_nth_cycle) but did not */         \
  X(lost_states)                                                                             \
  X(lost_controls)          /* same for controls (by state_seq) */                           \
  X(stale_controls_monitor) /* answered a state older than the newest one seen */            \
  /* a state seq or control state_seq more than kMaxSeqGap ahead: an anomaly, not lost */     \
  X(seq_jumps)                                                                               \
  X(seq_regressions) /* a writer's seq lower than its previous one: a new run or a replay */ \
  /* seqs skipped by a writer within kSettleSteps steps of its last jump or regression */      \
  X(gaps_after_anomaly)                                                                      \
  /* state and control writers heard (by DDS writer GUID), each with a seq stream of its own */ \
  X(writers_heard)                                                                           \
  /* samples of writers beyond kMaxTrackedWriters per direction, sharing one stream */        \
  X(writers_untracked)                                                                       \
  X(plant_controls_late)                                                                     \
  X(failsafe_entries) /* plant's */                                                          \
  X(duplicate_states) /* same state seq again (e.g. a lockstep resend) */                    \
  /* the plant republishes its initial state until the first control arrives: not counted */ \
  X(state_repeats_before_loop)                                                               \
  X(duplicate_controls)                                                                      \
  X(plant_controls_duplicate)                                                                \
  /* plant loop-latency samples that did not fit a PlantReport: not in the histograms */     \
  X(plant_samples_dropped)                                                                   \
  X(swap_events)

/// Counters of one vehicle (see QUAD_MONITOR_COUNTERS for each field).
struct Counters {
  uint64_t deadlineMisses() const {
    return deadline_missed_state + deadline_missed_control + plant_deadline_misses +
           controller_deadline_misses;
  }
  uint64_t lostSamples() const { return lost_states + lost_controls; }
  uint64_t staleControls() const { return stale_controls_monitor + plant_controls_late; }
  uint64_t duplicates() const {
    return duplicate_states + duplicate_controls + plant_controls_duplicate;
  }
  Counters& operator+=(const Counters& o);
  /// Saturating per field: a counter that went down (a process restart the monitor did not
  /// detect) gives 0, not 2^64.
  Counters operator-(const Counters& o) const;

#define QUAD_MONITOR_COUNTER_MEMBER(name) uint64_t name = 0;
  QUAD_MONITOR_COUNTERS(QUAD_MONITOR_COUNTER_MEMBER)
#undef QUAD_MONITOR_COUNTER_MEMBER
};

/// One counter: its field name (as in the source) and its member.
struct CounterField {
  const char* name;
  uint64_t Counters::*member;
};

inline constexpr std::array kCounterFields = {
#define QUAD_MONITOR_COUNTER_FIELD(name) CounterField{#name, &Counters::name},
    QUAD_MONITOR_COUNTERS(QUAD_MONITOR_COUNTER_FIELD)
#undef QUAD_MONITOR_COUNTER_FIELD
};
inline constexpr std::size_t kCounterCount = kCounterFields.size();

inline Counters& Counters::operator+=(const Counters& o) {
  for (const CounterField& f : kCounterFields) this->*f.member += o.*f.member;
  return *this;
}

inline Counters Counters::operator-(const Counters& o) const {
  Counters d;
  for (const CounterField& f : kCounterFields) {
    const uint64_t a = this->*f.member;
    const uint64_t b = o.*f.member;
    d.*f.member = a > b ? a - b : uint64_t{0};
  }
  return d;
}

/// The plant's cumulative PlantReport counters, summed over plant restarts, written into the
/// plant_* fields (and failsafe_entries) of a vehicle's Counters.
class PlantTotals {
 public:
  /// Folds in one report. A report whose report_index or cycles went down is a new plant run:
  /// the previous run's last report is kept as a base.
  void update(const pb::PlantReportRecord& r, Counters& counters);

 private:
  struct Snapshot {
    uint64_t report_index = 0;
    uint64_t cycles = 0;
    uint64_t deadline_misses = 0;
    uint64_t dds_deadline_misses = 0;
    uint64_t controls_late = 0;
    uint64_t failsafe_entries = 0;
    uint64_t controls_duplicate = 0;
    uint64_t samples_dropped = 0;

    void add(const Snapshot& o);
  };

  bool have_report_ = false;
  Snapshot last_;  // the running plant's newest report
  Snapshot base_;  // the sum over the previous runs
};

}  // namespace quad::monitor
