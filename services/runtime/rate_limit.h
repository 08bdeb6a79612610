#pragma once

#include <atomic>
#include <cstdint>
#include <limits>

namespace quad::services {

/// At most one log message per period for one kind of event, from any thread, lock-free (the
/// services log their warnings through it, never once per cycle). The calls refused in between
/// are counted and handed to the next allowed one.
class RateLimiter {
 public:
  explicit RateLimiter(int64_t period_ns = 1'000'000'000) : period_ns_(period_ns) {}

  /// True if a message may be logged at `now_ns` (steady clock); then *suppressed is the number
  /// of calls refused since the previous allowed one.
  bool allow(int64_t now_ns, uint64_t* suppressed) {
    int64_t next = next_ns_.load(std::memory_order_relaxed);
    if (now_ns < next ||
        !next_ns_.compare_exchange_strong(next, now_ns + period_ns_, std::memory_order_relaxed)) {
      suppressed_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    *suppressed = suppressed_.exchange(0, std::memory_order_relaxed);
    return true;
  }

 private:
  const int64_t period_ns_;
  std::atomic<int64_t> next_ns_{std::numeric_limits<int64_t>::min()};
  std::atomic<uint64_t> suppressed_{0};
};

}  // namespace quad::services
