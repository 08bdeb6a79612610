#pragma once

#include <chrono>
#include <cstdint>

namespace quad::services {

/// CLOCK_MONOTONIC [ns]: one host's steady clock, for intervals measured on one host (loop
/// latency, solve time, the plant's period).
inline int64_t steadyNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

/// CLOCK_REALTIME [ns since the Unix epoch]: the clock DDS source/reception timestamps use;
/// comparable between hosts only when their clocks are synchronized.
inline int64_t systemNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace quad::services
