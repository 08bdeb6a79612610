#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <mutex>
#include <stdexcept>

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

/// A token bucket: at most `burst` events at once, `rate_per_s` a second on average over any
/// longer span. It starts full. Thread-safe; times are the caller's (steady clock) so that tests
/// can drive it.
class TokenBucket {
 public:
  /// rate_per_s in (0, 1e6], burst >= 1; otherwise throws std::invalid_argument.
  TokenBucket(double rate_per_s, uint32_t burst)
      : rate_per_ns_(rate_per_s * 1e-9), burst_(static_cast<double>(burst)), tokens_(burst_) {
    if (!(rate_per_s > 0.0 && rate_per_s <= 1e6) || burst < 1) {
      throw std::invalid_argument("TokenBucket: rate_per_s must be in (0, 1e6] and burst >= 1");
    }
  }

  /// Takes a token at `now_ns` if one is there. A time before the latest one seen adds nothing.
  bool take(int64_t now_ns) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (has_last_ && now_ns > last_ns_) {
      tokens_ = std::min(burst_, tokens_ + static_cast<double>(now_ns - last_ns_) * rate_per_ns_);
    }
    if (!has_last_ || now_ns > last_ns_) last_ns_ = now_ns;
    has_last_ = true;
    if (tokens_ < 1.0) return false;
    tokens_ -= 1.0;
    return true;
  }

 private:
  const double rate_per_ns_;
  const double burst_;
  std::mutex mutex_;
  double tokens_;
  int64_t last_ns_ = 0;
  bool has_last_ = false;
};

}  // namespace quad::services
