#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>

namespace quad::services {

/// CLOCK_MONOTONIC [ns]: one host's steady clock, for intervals measured on one host (loop
/// latency, solve time, the plant's period).
inline int64_t steadyNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

/// A duration in seconds as whole nanoseconds (rounded to the nearest).
inline int64_t secondsToNs(double s) {
  return static_cast<int64_t>(std::llround(s * 1e9));
}

/// CLOCK_REALTIME [ns since the Unix epoch]: the clock DDS source/reception timestamps use;
/// comparable between hosts only when their clocks are synchronized.
inline int64_t systemNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace quad::services
