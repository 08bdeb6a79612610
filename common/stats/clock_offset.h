#pragma once
// The offset between two hosts' clocks, estimated from the four timestamps of each control cycle
// (NTP's on-wire method, RFC 5905 section 8), so that one-way latencies can be read per direction
// across hosts whose clocks differ. Plain C++, no middleware, fixed memory.
//
// Clock A is the one that starts an exchange (the plant: it publishes a state and receives the
// control that answers it); clock B answers (the controller). For one exchange [ns]:
//   t1  A sends (the state's source timestamp, clock A)
//   t2  B receives it (clock B)
//   t3  B sends the answer (the control's source timestamp, clock B)
//   t4  A receives the answer (clock A)
// round trip  delta = (t4 - t1) - (t3 - t2)   time on the wire, both ways (B's own time removed)
// offset      theta = ((t2 - t1) + (t3 - t4)) / 2   clock B minus clock A
// If neither one-way delay is negative, the true offset lies within theta +- delta / 2: the
// exchange with the smallest round trip bounds it most tightly, which is the estimate kept here
// (the minimum filter of NTP and of Paxson's one-way measurements).

#include <array>
#include <cstddef>
#include <cstdint>

#include "common/stats/histogram.h"

namespace quad::stats {

/// One two-way exchange: t1..t4 as in the header comment [ns]; t1 and t4 on clock A, t2 and t3 on
/// clock B. Any epoch, the same on each clock.
struct TimeExchange {
  int64_t t1_ns = 0;
  int64_t t2_ns = 0;
  int64_t t3_ns = 0;
  int64_t t4_ns = 0;
};

/// What an exchange says of the two clocks, or why it says nothing.
enum class ExchangeVerdict {
  kAccepted,
  kNotCausal,  ///< t4 < t1 or t3 < t2, or B's time exceeds the round trip (delta < 0)
  kTooOld,     ///< t1 lies before the window that already holds newer exchanges
  kOverflow,   ///< a difference does not fit in 63 bits (a stamp that is not a time)
};

/// The estimate of clock B minus clock A.
struct ClockOffsetEstimate {
  bool valid = false;        ///< false until the window holds an accepted exchange
  double offset_ns = 0;      ///< theta of the window's exchange with the smallest round trip [ns]
  double bound_ns = 0;       ///< half that round trip: |true offset - offset_ns| <= bound_ns [ns]
  int64_t reference_ns = 0;  ///< t1 of that exchange (clock A) [ns]
  /// Drift of B against A [ppm = us per s], the least-squares slope of the best exchange of each
  /// sub-window over its t1; valid with at least 2 sub-windows whose bests lie >= 1 sub-window
  /// apart. 0 when not valid.
  double drift_ppm = 0;
  bool drift_valid = false;
  uint64_t exchanges = 0;  ///< accepted exchanges in the window
};

struct ClockOffsetOptions {
  int64_t subwindow_ns = 1'000'000'000;  ///< length of one sub-window [ns], > 0
  int subwindows = 10;                   ///< sub-windows in the window, in [2, kMaxSubwindows]
};

/// Sliding-window minimum-round-trip estimator. Memory is fixed (one best exchange per
/// sub-window); add() and estimate() are O(subwindows) at most, with no allocation. Not
/// thread-safe: one owner thread.
class ClockOffsetEstimator {
 public:
  static constexpr int kMaxSubwindows = 64;

  /// @throws std::invalid_argument naming the option when subwindow_ns <= 0 or subwindows is
  ///         outside [2, kMaxSubwindows].
  explicit ClockOffsetEstimator(ClockOffsetOptions options = {});

  /// Takes one exchange. The window ends at the sub-window of the newest t1 accepted so far; an
  /// exchange newer than that moves it on (older sub-windows are dropped). Rejected exchanges
  /// change nothing and are counted by verdict.
  ExchangeVerdict add(const TimeExchange& exchange);

  ClockOffsetEstimate estimate() const;
  /// Forgets every exchange (for another clock B: a new answering host); the rejection counts
  /// stay.
  void reset();

  uint64_t rejected(ExchangeVerdict verdict) const;
  const ClockOffsetOptions& options() const { return options_; }

  /// One-way delays of an exchange [ns] given an offset theta (B - A): A to B is
  /// t2 - t1 - theta, B to A is t4 - t3 + theta. Each is off by at most the offset's bound.
  static double forwardDelayNs(const TimeExchange& e, double offset_ns);
  static double backwardDelayNs(const TimeExchange& e, double offset_ns);

 private:
  struct Subwindow {
    int64_t index = 0;  // floor(t1 / subwindow_ns)
    bool used = false;
    uint64_t count = 0;
    int64_t best_round_trip_ns = 0;
    double best_offset_ns = 0;
    int64_t best_t1_ns = 0;
  };

  /// The oldest sub-window index in the window (saturating at INT64_MIN).
  int64_t oldestIndex() const;
  bool inWindow(const Subwindow& s) const;

  ClockOffsetOptions options_;
  std::array<Subwindow, kMaxSubwindows> ring_{};
  bool any_ = false;
  int64_t newest_index_ = 0;
  uint64_t rejected_not_causal_ = 0;
  uint64_t rejected_too_old_ = 0;
  uint64_t rejected_overflow_ = 0;
};

/// One-way latency per direction from the exchanges of a loop: each exchange goes into the
/// offset estimate, then its two one-way delays, corrected with the estimate that includes it,
/// into one histogram per direction. On one host (one clock) the raw differences are exact and
/// the corrected ones are off by half the best exchange's asymmetry; across hosts only the
/// corrected ones mean anything. Fixed memory; not thread-safe (one owner, or external locking).
class OneWayLatency {
 public:
  /// @throws std::invalid_argument as ClockOffsetEstimator.
  explicit OneWayLatency(ClockOffsetOptions options = {});

  /// The estimator's verdict; only an accepted exchange is recorded. A corrected delay below 0
  /// (the estimate's error exceeded that delay) is not recorded but counted by its histogram
  /// (rejectedCount()). forward_ns / backward_ns (may be null) receive the delays as recorded
  /// [ns], -1 for one not recorded (a refused exchange, or a negative delay).
  ExchangeVerdict add(const TimeExchange& exchange, int64_t* forward_ns = nullptr,
                      int64_t* backward_ns = nullptr);

  /// Starts the offset estimate again (the answers now come from another clock: a standby that
  /// took over on another host); the histograms keep what was recorded.
  void restartClock() {
    clock_.reset();
    ++clock_restarts_;
  }
  uint64_t clockRestarts() const { return clock_restarts_; }

  const ClockOffsetEstimator& clock() const { return clock_; }
  const LatencyHistogram& forward() const { return forward_; }    ///< A to B (plant to controller)
  const LatencyHistogram& backward() const { return backward_; }  ///< B to A (controller to plant)
  /// The largest bound of an estimate any recorded delay was corrected with [ns]: every recorded
  /// delay is within this of its true value (if no one-way delay was negative).
  double largestBoundUsedNs() const { return largest_bound_ns_; }

 private:
  ClockOffsetEstimator clock_;
  LatencyHistogram forward_;
  LatencyHistogram backward_;
  double largest_bound_ns_ = 0;
  uint64_t clock_restarts_ = 0;
};

}  // namespace quad::stats
