#include "services/monitor/sequence_tracker.h"

#include <cstring>

namespace quad::monitor {

SequenceTracker::Stream& SequenceTracker::find(Streams& streams, std::string_view writer,
                                               bool* fresh, Counters& counters) {
  Key key{};  // the unknown writer: all zeros
  if (writer.size() == key.size()) std::memcpy(key.data(), writer.data(), key.size());
  *fresh = false;
  for (std::size_t i = 0; i < kMaxTrackedWriters; ++i) {
    Stream& s = streams[i];
    if (s.used && s.key == key) return s;
    if (!s.used) {
      s.used = true;
      s.key = key;
      *fresh = true;
      ++counters.writers_heard;
      return s;
    }
  }
  ++counters.writers_untracked;
  return streams[kMaxTrackedWriters];
}

bool SequenceTracker::onState(uint64_t seq, bool final_state, Counters& counters,
                              std::string_view writer) {
  bool fresh = false;
  Stream& s = find(states_, writer, &fresh, counters);
  bool new_run = fresh && have_state_;  // another writer after the first: a new plant process
  if (s.have) {
    if (seq == s.last) {
      ++(loop_started_ ? counters.duplicate_states : counters.state_repeats_before_loop);
    } else if (seq > s.last && seq - s.last > kMaxSeqGap) {
      ++counters.seq_jumps;
      s.unsettled = kSettleSteps;
    } else if (seq > s.last) {
      countGap(s, seq, &counters.lost_states, counters);
    } else {
      ++counters.seq_regressions;
      s.unsettled = kSettleSteps;
      new_run = true;
    }
  }
  if (new_run) {
    for (Stream& c : controls_) c.have = false;  // the new run's controls start afresh
    loop_started_ = false;
  }
  have_state_ = true;
  s.have = true;
  s.last = seq;
  ended_ = final_state;
  return new_run;
}

void SequenceTracker::onControl(uint64_t state_seq, Counters& counters, std::string_view writer) {
  loop_started_ = true;
  bool fresh = false;
  Stream& s = find(controls_, writer, &fresh, counters);
  if (s.have) {
    if (state_seq == s.last) {
      ++counters.duplicate_controls;
    } else if (state_seq > s.last && state_seq - s.last > kMaxSeqGap) {
      ++counters.seq_jumps;
      s.unsettled = kSettleSteps;
    } else if (state_seq > s.last) {
      countGap(s, state_seq, &counters.lost_controls, counters);
    } else {
      ++counters.seq_regressions;
      s.unsettled = kSettleSteps;
    }
  }
  s.have = true;
  s.last = state_seq;
  // The state stream this control most likely answers: the one whose newest seq is nearest.
  const Stream* nearest = nullptr;
  uint64_t distance = 0;
  for (const Stream& st : states_) {
    if (!st.have) continue;
    const uint64_t d = st.last > state_seq ? st.last - state_seq : state_seq - st.last;
    if (nearest == nullptr || d < distance) {
      nearest = &st;
      distance = d;
    }
  }
  if (nearest != nullptr && state_seq < nearest->last) ++counters.stale_controls_monitor;
}

void SequenceTracker::countGap(Stream& s, uint64_t seq, uint64_t* lost,
                               Counters& counters) const {
  const uint64_t missed = missedMultiples(s.last, seq, every_nth_cycle_);
  if (s.unsettled > 0) {
    --s.unsettled;
    counters.gaps_after_anomaly += missed;
  } else {
    *lost += missed;
  }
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
