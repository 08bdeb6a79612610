#pragma once

// The controller's watch of its own answers, kept per state writer slot (state_writers.h): the
// control DEADLINE (loop.deadline_s) between two answers to one writer's real-time states, and
// whether that writer's plant is flying (a state came and it was not the final one). Kept per
// writer so that another writer of the same vehicle (a new run, a replay, a hostile participant)
// neither restarts nor fills the watch of the plant's states: its seqs going back start a watch
// of its own slot only, its final state ends only its own flight.
//
// Per slot, one watch runs from the answer to a writer's state 1 to the answer to its final
// state: state 0 (resent every 10 ms until answered) is no loop yet, and a seq lower than the
// last one answered in that slot is a new run, so the silence before it is no miss. Lockstep
// states are not watched (the caller does not pass them): there the pace is the controller's own.
//
// DDS-free. Threads: answered(), forget() from the control path only; misses(), maxGapNs(),
// flying() from any thread.

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <utility>

#include "services/controller/state_writers.h"
#include "services/runtime/deadline_counter.h"

namespace quad::controller {

class AnswerWatches {
 public:
  /// `deadline_ns`: loop.deadline_s [ns], > 0 (std::invalid_argument otherwise).
  explicit AnswerWatches(int64_t deadline_ns);

  /// A real-time state of slot `slot` (< kStateWriterSlots; larger ones are the overflow slot)
  /// was answered at `now_ns` (steady clock [ns]). @return the gap since the slot's previous
  /// answer and the deadlines it missed (0 when this answer starts a watch).
  services::DeadlineCounter::Gap answered(std::size_t slot, uint64_t seq, bool final_state,
                                          int64_t now_ns);
  /// A state of slot `slot` arrived (answered or not): marks its writer flying unless the state
  /// is final.
  void stateArrived(std::size_t slot, bool final_state);
  /// The slot was given to a new writer: its watch and its flight start afresh.
  void forget(std::size_t slot);

  /// Deadlines missed, summed over the slots.
  uint64_t misses() const;
  /// Longest gap between two answers of one watch of any slot [ns].
  int64_t maxGapNs() const;
  /// Some writer's plant is flying (its last state was not final).
  bool flying() const { return flying_.load(std::memory_order_relaxed) != 0; }

 private:
  struct Watch {
    explicit Watch(int64_t deadline_ns) : deadline(deadline_ns) {}
    services::DeadlineCounter deadline;
    bool have_answered = false;
    uint64_t last_answered_seq = 0;
  };
  static std::size_t clamp(std::size_t slot) {
    return slot < kStateWriterSlots ? slot : kStateWriterSlots - 1;
  }
  template <std::size_t... I>
  static std::array<Watch, sizeof...(I)> make(int64_t ns, std::index_sequence<I...>) {
    return {{(static_cast<void>(I), Watch(ns))...}};
  }

  std::array<Watch, kStateWriterSlots> watches_;
  std::atomic<uint32_t> flying_{0};  ///< bit s: slot s's writer is flying (control path writes)
  static_assert(kStateWriterSlots <= 32, "one bit per slot");
};

}  // namespace quad::controller
