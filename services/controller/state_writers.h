#pragma once

// The writers of quad/vehicle_state that the controller hears, told apart by their DDS writer
// GUID, in a fixed table: each gets a slot for its own sequence accounting (ControlLoop) and its
// own admission bucket, so that a second writer of the same vehicle (a stale or hostile
// participant, a replayed recording) neither corrupts the seq accounting of the plant's writer
// nor, by flooding, takes the control path's time from it.
//
//  * Slots: kMaxStateWriters. A new writer takes a free slot, else the slot of the writer heard
//    least recently if that one has been silent for kWriterIdleNs; otherwise it shares the
//    overflow slot (index kMaxStateWriters) with every other writer that did not fit, counted
//    in overflows().
//  * Admission: each slot is a token bucket of `rate_hz` states per second holding at most
//    `burst` tokens; a state without a token is not admitted (dropped before any solve, counted
//    in dropped()). The controller sets rate_hz to kStateRateFactor x loop.rate_hz: a real-time
//    plant publishes at the loop rate, a lockstep one at most one new state per answer.
//  * Demotion: a writer whose seq just jumped or went back (ControlLoop reports it; a plant's
//    own seq only ever advances) is admitted for kDemotionNs at `demoted_rate_hz` with one token
//    at most (the controller: kDemotedRateFactor x loop.rate_hz), counted in demotions(). A
//    writer of such anomalies thus costs the control path few solves, each of which, with the
//    classic law, may be a cold one: it is the solves, not the samples, that would take the
//    control path's time from the plant.
//
// DDS-free and not synchronised: the control path (one thread at a time) calls onState().
// Counters are atomics, readable from any thread.

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

namespace quad::controller {

/// A DDS writer's GUID (SampleInfo.publication_handle): 12 bytes of prefix, 4 of entity id.
using WriterKey = std::array<uint8_t, 16>;

/// Writers with a slot of their own; further ones share the overflow slot.
inline constexpr std::size_t kMaxStateWriters = 8;
/// Slots ControlLoop keeps seq accounting for: kMaxStateWriters plus the overflow slot.
inline constexpr std::size_t kStateWriterSlots = kMaxStateWriters + 1;
/// A writer silent for this long may lose its slot to a new one [ns].
inline constexpr int64_t kWriterIdleNs = 1'000'000'000;
/// Admitted states per writer and second, in multiples of loop.rate_hz.
inline constexpr double kStateRateFactor = 4.0;
/// Tokens a writer may save up, in seconds of its admitted rate [s].
inline constexpr double kStateBurstS = 0.05;
/// A demoted writer's admitted states per second, in multiples of loop.rate_hz.
inline constexpr double kDemotedRateFactor = 0.1;
/// How long a demotion lasts after the writer's latest seq anomaly [ns].
inline constexpr int64_t kDemotionNs = 1'000'000'000;

class StateWriters {
 public:
  struct Admission {
    std::size_t slot = 0;   ///< [0, kMaxStateWriters]; kMaxStateWriters: the overflow slot
    bool fresh = false;     ///< the slot was just given to this writer: its seq history is new
    bool admitted = false;  ///< a token was left: solve it; false: drop it
  };

  /// @param rate_hz          admitted states per second and writer, > 0 and finite
  /// @param burst            tokens a bucket holds, >= 1
  /// @param demoted_rate_hz  admitted states per second of a demoted writer, in (0, rate_hz]
  /// @throws std::invalid_argument otherwise
  StateWriters(double rate_hz, double burst, double demoted_rate_hz);

  /// A state of `writer` arrived at `now_ns` (steady clock [ns], non-decreasing).
  Admission onState(const WriterKey& writer, int64_t now_ns);
  /// The writer in `slot` (an Admission's) showed a seq anomaly at `now_ns`: it is demoted until
  /// now_ns + kDemotionNs.
  void demote(std::size_t slot, int64_t now_ns);

  /// Writers given a slot so far (a writer that comes back after losing its slot counts again).
  uint64_t writersSeen() const { return seen_.load(std::memory_order_relaxed); }
  /// States of writers that found no slot (handled in the shared overflow slot).
  uint64_t overflows() const { return overflows_.load(std::memory_order_relaxed); }
  /// States not admitted (beyond their writer's rate).
  uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }
  /// Demotions begun (a writer already demoted extends its demotion without a count).
  uint64_t demotions() const { return demotions_.load(std::memory_order_relaxed); }

 private:
  struct Slot {
    bool used = false;
    WriterKey key{};
    int64_t last_ns = 0;
    double tokens = 0.0;
    int64_t demoted_until_ns = 0;  ///< demoted while now < this (and demoted is set)
    bool demoted = false;
  };
  bool take(Slot& s, int64_t now_ns);

  const double rate_per_ns_;
  const double burst_;
  const double demoted_rate_per_ns_;
  std::array<Slot, kStateWriterSlots> slots_{};  // the last one: overflow
  std::atomic<uint64_t> seen_{0};
  std::atomic<uint64_t> overflows_{0};
  std::atomic<uint64_t> dropped_{0};
  std::atomic<uint64_t> demotions_{0};
};

}  // namespace quad::controller
