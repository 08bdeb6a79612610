#pragma once

// A fixed delay of d whole loop periods on a sampled signal, the one both the offline loop
// (closed_loop.h) and the lockstep plant (services/plant/plant_core.h) apply to the control, so
// that the two delayed loops are the same by construction.
//
// push() of entry n returns entry n - d; for the first d entries (n < d), when no entry n - d
// exists, it returns entry 0: the first control is held until the delayed stream starts. With
// d = 0, push() returns what it was given. Storage: d + 1 entries, allocated once at
// construction; push() never allocates.

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace quad::sim {

/// Upper bound of the delay [periods] (config plant.lockstep_delay_periods and
/// simulation.delay_periods): 10 s at 1 kHz.
inline constexpr long kMaxDelayPeriods = 10000;

template <typename T>
class DelayLine {
 public:
  /// @throws std::invalid_argument unless 0 <= periods <= kMaxDelayPeriods.
  explicit DelayLine(long periods) : periods_(checked(periods)) {
    ring_.resize(static_cast<std::size_t>(periods_) + 1);
  }

  /// Stores entry n (n = number of earlier pushes) and returns entry max(0, n - d).
  const T& push(const T& value) {
    const std::size_t size = ring_.size();
    ring_[static_cast<std::size_t>(count_ % size)] = value;
    const uint64_t out =
        count_ >= static_cast<uint64_t>(periods_) ? count_ - static_cast<uint64_t>(periods_) : 0;
    ++count_;
    // Entry 0 stays in slot 0 until push d + 1 overwrites it, after every use of it.
    return ring_[static_cast<std::size_t>(out % size)];
  }

  long periods() const { return periods_; }
  /// Index n - d (or 0) of the entry the last push() returned; 0 before the first push.
  uint64_t lastOutputIndex() const {
    if (count_ == 0) return 0;
    const uint64_t n = count_ - 1;
    return n >= static_cast<uint64_t>(periods_) ? n - static_cast<uint64_t>(periods_) : 0;
  }

 private:
  static long checked(long periods) {
    if (periods < 0 || periods > kMaxDelayPeriods) {
      throw std::invalid_argument("DelayLine: delay of " + std::to_string(periods) +
                                  " periods: must be in [0, " + std::to_string(kMaxDelayPeriods) +
                                  "]");
    }
    return periods;
  }

  long periods_;
  std::vector<T> ring_;
  uint64_t count_ = 0;
};

}  // namespace quad::sim
