#pragma once

// Deadlines of a periodic loop on a steady clock, without drift: tick k of a schedule that
// started at base is base + round(k * period), so a period that is not a whole number of ns
// (1/3 kHz = 333 333.3 ns) does not accumulate its rounding error (adding a rounded period
// every tick drifts by about 1 us per second at 3 kHz).

#include <cmath>
#include <cstdint>
#include <stdexcept>

namespace quad::plant {

class PeriodicSchedule {
 public:
  /// `period_ns` > 0 and finite [ns]; `start_ns`: the schedule's origin (tick 0) [ns].
  /// @throws std::invalid_argument for a period that is not finite and > 0.
  PeriodicSchedule(double period_ns, int64_t start_ns) : period_ns_(period_ns), base_ns_(start_ns) {
    if (!(period_ns > 0.0) || !std::isfinite(period_ns)) {
      throw std::invalid_argument("PeriodicSchedule: the period must be finite and > 0 ns");
    }
  }

  /// Advances to the next tick and returns its time [ns].
  int64_t next() {
    ++ticks_;
    return current();
  }
  /// The time of the current tick [ns] (the origin before the first next()).
  int64_t current() const {
    return base_ns_ + static_cast<int64_t>(std::llround(static_cast<double>(ticks_) * period_ns_));
  }
  /// Starts the schedule again from `now_ns` (tick 0): after an overrun the loop holds its
  /// rate from now instead of catching up in a burst.
  void restartAt(int64_t now_ns) {
    base_ns_ = now_ns;
    ticks_ = 0;
  }

 private:
  double period_ns_;
  int64_t base_ns_;
  uint64_t ticks_ = 0;
};

}  // namespace quad::plant
