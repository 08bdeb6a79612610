#pragma once

// Sequence tracking of one vehicle: lost, duplicate and stale samples from the state seqs and the
// controls' state_seqs in reception order, and whether the loop is running (for the monitor's
// deadline misses).
//
// Seqs are accounted per DDS writer (the run log's writer_guid): a second writer of a vehicle's
// states or controls (a replay, a stale or hostile participant, a second controller) has its own
// stream, so interleaved writers are never read as lost or duplicate samples of one another.
// Each direction tracks kMaxTrackedWriters writers by GUID; further ones share one overflow
// stream (counted in writers_untracked). A record without a writer id (16 bytes) is the
// "unknown" writer, a stream of its own.
//
// With monitor.every_nth_cycle = N the monitor receives only the cycles whose seq is a multiple
// of N, so only the multiples missing between two received seqs are lost.
//
// A writer's gaps count as lost only while its stream is settled: after a jump or a regression
// the next kSettleSteps forward steps of that writer are counted in gaps_after_anomaly instead.
// Right after an anomaly the seqs no longer say what was sent (a foreign writer interleaving
// several seq streams, a replay), so a gap there is no evidence of a lost sample; an honest
// plant's or controller's stream never jumps or goes back and is counted from its first sample.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "services/contract/codes.h"
#include "services/monitor/counters.h"

namespace quad::monitor {

/// Multiples of n (>= 1) strictly between seqs a < b: the samples missing between them.
inline constexpr uint64_t missedMultiples(uint64_t a, uint64_t b, uint64_t n) {
  return (b - 1) / n - a / n;
}

/// A forward jump of more than this is an anomaly, not lost samples (services/contract/codes.h).
inline constexpr uint64_t kMaxSeqGap = contract::kMaxSeqGap;
/// Forward steps of a writer after a jump or a regression whose gaps are not counted as lost.
inline constexpr uint32_t kSettleSteps = 8;
/// Writers per direction (states, controls) and vehicle with a seq stream of their own.
inline constexpr std::size_t kMaxTrackedWriters = 8;

class SequenceTracker {
 public:
  /// @param every_nth_cycle  N >= 1 (checked by the caller).
  explicit SequenceTracker(uint64_t every_nth_cycle) : every_nth_cycle_(every_nth_cycle) {}

  /// Counts the lost, duplicate and repeated states of a state with `seq` from `writer` (its
  /// 16-byte GUID; anything else is the unknown writer) into `counters`. Returns true if this
  /// starts a new run: the writer's seq is lower than its previous one (a new plant run or a
  /// replay; counted in seq_regressions), or the writer is heard for the first time after
  /// another one (a new plant process), which also forgets the controls and the loop. A jump of
  /// more than kMaxSeqGap seqs is counted in seq_jumps, not as lost.
  bool onState(uint64_t seq, bool final_state, Counters& counters, std::string_view writer = {});

  /// Counts the lost, duplicate and stale controls of a control answering `state_seq` from
  /// `writer`. A lower state_seq than that writer's previous control (a new controller or plant
  /// run) resynchronizes (seq_regressions); a jump of more than kMaxSeqGap is counted in
  /// seq_jumps, not as lost. Stale: it answers a state older than the newest one of the state
  /// writer whose newest seq is nearest to state_seq.
  void onControl(uint64_t state_seq, Counters& counters, std::string_view writer = {});

  /// Counts `count` monitor deadline misses of the state (else the control) reader: outside the
  /// loop before the first control and after the final state.
  void onDeadlineMissed(bool state_reader, uint64_t count, Counters& counters) const;

  bool loopRunning() const { return loop_started_ && !ended_; }

 private:
  using Key = std::array<uint8_t, 16>;
  struct Stream {
    bool used = false;  // the slot belongs to `key` (the overflow slot: to every latecomer)
    Key key{};
    bool have = false;  // a seq was seen in this run
    uint64_t last = 0;
    uint32_t unsettled = 0;  // forward steps left before gaps count as lost again
  };
  /// A forward step of `s` to `seq` (at most kMaxSeqGap): its gap into `lost` if `s` is
  /// settled, else into gaps_after_anomaly.
  void countGap(Stream& s, uint64_t seq, uint64_t* lost, Counters& counters) const;
  /// kMaxTrackedWriters streams and the overflow one.
  using Streams = std::array<Stream, kMaxTrackedWriters + 1>;
  /// The stream of `writer`, taking a free one if it is new (*fresh set), else the overflow one.
  static Stream& find(Streams& streams, std::string_view writer, bool* fresh,
                      Counters& counters);

  uint64_t every_nth_cycle_;
  Streams states_{};
  Streams controls_{};
  bool have_state_ = false;    // a state of any writer was seen
  bool loop_started_ = false;  // a control was seen in this run
  bool ended_ = false;         // the newest state was a plant's final one
};

}  // namespace quad::monitor
