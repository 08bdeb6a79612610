#pragma once

// Sequence tracking of one vehicle: lost, duplicate and stale samples from the state seqs and the
// controls' state_seqs in reception order, and whether the loop is running (for the monitor's
// deadline misses).
//
// With monitor.every_nth_cycle = N the monitor receives only the cycles whose seq is a multiple
// of N, so only the multiples missing between two received seqs are lost.

#include <cstdint>

#include "services/contract/codes.h"
#include "services/monitor/counters.h"

namespace quad::monitor {

/// Multiples of n (>= 1) strictly between seqs a < b: the samples missing between them.
inline constexpr uint64_t missedMultiples(uint64_t a, uint64_t b, uint64_t n) {
  return (b - 1) / n - a / n;
}

/// A forward jump of more than this is an anomaly, not lost samples (services/contract/codes.h).
inline constexpr uint64_t kMaxSeqGap = contract::kMaxSeqGap;

class SequenceTracker {
 public:
  /// @param every_nth_cycle  N >= 1 (checked by the caller).
  explicit SequenceTracker(uint64_t every_nth_cycle) : every_nth_cycle_(every_nth_cycle) {}

  /// Counts the lost, duplicate and repeated states of a state with `seq` into `counters`.
  /// Returns true if seq is lower than the newest one: a new plant run or a foreign writer (a
  /// best-effort reader drops older samples of one writer; counted in seq_regressions), which
  /// also forgets the controls and the loop. A jump of more than kMaxSeqGap seqs is counted in
  /// seq_jumps, not as lost.
  bool onState(uint64_t seq, bool final_state, Counters& counters);

  /// Counts the lost, duplicate and stale controls of a control answering `state_seq`. A lower
  /// state_seq than the previous control's (a new controller or plant run) resynchronizes
  /// (seq_regressions); a jump of more than kMaxSeqGap is counted in seq_jumps, not as lost.
  void onControl(uint64_t state_seq, Counters& counters);

  /// Counts `count` monitor deadline misses of the state (else the control) reader: outside the
  /// loop before the first control and after the final state.
  void onDeadlineMissed(bool state_reader, uint64_t count, Counters& counters) const;

  bool loopRunning() const { return loop_started_ && !ended_; }

 private:
  uint64_t every_nth_cycle_;
  bool have_state_ = false;
  uint64_t last_state_seq_ = 0;  // also the newest: a lower seq starts a new run
  bool have_control_ = false;
  uint64_t last_control_seq_ = 0;
  bool loop_started_ = false;  // a control was seen
  bool ended_ = false;         // the newest state was the plant's final one
};

}  // namespace quad::monitor
