#include "services/monitor/sequence_tracker.h"

namespace quad::monitor {

bool SequenceTracker::onState(uint64_t seq, bool final_state, Counters& counters) {
  bool new_run = false;
  if (have_state_) {
    if (seq == last_state_seq_) {
      ++(loop_started_ ? counters.duplicate_states : counters.state_repeats_before_loop);
    } else if (seq > last_state_seq_ && seq - last_state_seq_ > kMaxSeqGap) {
      ++counters.seq_jumps;
    } else if (seq > last_state_seq_) {
      counters.lost_states += missedMultiples(last_state_seq_, seq, every_nth_cycle_);
    } else {
      ++counters.seq_regressions;
      have_control_ = false;
      loop_started_ = false;
      new_run = true;
    }
  }
  have_state_ = true;
  last_state_seq_ = seq;
  ended_ = final_state;
  return new_run;
}

void SequenceTracker::onControl(uint64_t state_seq, Counters& counters) {
  loop_started_ = true;
  if (have_control_) {
    if (state_seq == last_control_seq_) {
      ++counters.duplicate_controls;
    } else if (state_seq > last_control_seq_ && state_seq - last_control_seq_ > kMaxSeqGap) {
      ++counters.seq_jumps;
    } else if (state_seq > last_control_seq_) {
      counters.lost_controls += missedMultiples(last_control_seq_, state_seq, every_nth_cycle_);
    } else {
      ++counters.seq_regressions;
    }
  }
  have_control_ = true;
  last_control_seq_ = state_seq;
  if (have_state_ && state_seq < last_state_seq_) ++counters.stale_controls_monitor;
}

void SequenceTracker::onDeadlineMissed(bool state_reader, uint64_t count,
                                       Counters& counters) const {
  if (!loopRunning()) {
    counters.deadline_missed_outside_loop += count;
  } else if (state_reader) {
    counters.deadline_missed_state += count;
  } else {
    counters.deadline_missed_control += count;
  }
}

}  // namespace quad::monitor
