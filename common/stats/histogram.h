#pragma once

// Latency histogram with fixed memory and a bounded relative error (the HdrHistogram layout).
//
// Values are non-negative integer durations in nanoseconds [ns]. The value range
// [0, highest_trackable_ns] is split into buckets whose width doubles from one to the next; each
// bucket is split into 2^k equal sub-buckets, with 2^k >= 2 * 10^significant_digits. Every
// recorded value therefore lands in a sub-bucket no wider than 10^-significant_digits of the
// value (values below 2^k are kept exactly: lowest discernible value 1 ns).
//
// Contract:
//  * Memory is allocated once, in the constructor. record()/recordN(), merge(), reset() and
//    every query never allocate. Copying allocates (one vector); a moved-from histogram is a
//    copy, so no object is ever left without its counts.
//  * Nothing is lost silently: a negative value is not recorded but counted in rejectedCount();
//    a value above highestTrackable() is recorded in the top bucket (as highestTrackable()) and
//    also counted in overflowCount().
//  * count(), min(), max() and mean() are exact over every accepted value, overflowed ones
//    included with their true value. On an empty histogram they return 0.
//  * percentile(p) is the nearest-rank percentile: the smallest recorded value v such that at
//    least p % of the recorded values are <= v (rank ceil(p / 100 * count()), at least 1). It is
//    reported as the upper end of v's sub-bucket, clamped to [min(), max()], so for a value that
//    did not overflow
//        exact <= percentile(p) <= exact * (1 + 10^-significant_digits)
//    (0.1 % with the default 3 digits). Ranks 1 and count() are exact (min() and max()), so
//    percentile(0) == min() and percentile(100) == max(). Other percentiles that fall in the top
//    bucket are under-reported when overflowCount() > 0.
//  * Not thread-safe: one writer, or external locking; merge() per-thread histograms instead.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace quad::stats {

class LatencyHistogram {
 public:
  static constexpr int64_t kDefaultHighestTrackableNs = 10'000'000'000;  // 10 s
  static constexpr int kDefaultSignificantDigits = 3;                    // 0.1 %
  static constexpr int kMinSignificantDigits = 1;
  static constexpr int kMaxSignificantDigits = 5;

  /// @param highest_trackable_ns  largest value recorded without overflow [ns], >= 2.
  /// @param significant_digits    decimal digits of resolution, in [1, 5]: relative error of a
  ///                              percentile <= 10^-significant_digits.
  /// @throws std::invalid_argument if an argument is out of range.
  explicit LatencyHistogram(int64_t highest_trackable_ns = kDefaultHighestTrackableNs,
                            int significant_digits = kDefaultSignificantDigits);

  LatencyHistogram(const LatencyHistogram&) = default;
  LatencyHistogram& operator=(const LatencyHistogram&) = default;

  /// Records one value [ns]. Never allocates; O(1).
  void record(int64_t value_ns) { recordN(value_ns, 1); }
  /// Records `n` occurrences of one value [ns] (n == 0 is a no-op).
  void recordN(int64_t value_ns, uint64_t n);

  /// Number of recorded values (overflowed ones included, rejected ones not).
  uint64_t count() const { return total_; }
  /// Values above highestTrackable(), recorded in the top bucket.
  uint64_t overflowCount() const { return overflow_; }
  /// Negative values, not recorded.
  uint64_t rejectedCount() const { return rejected_; }

  /// Exact smallest / largest recorded value [ns]; 0 when empty.
  int64_t min() const { return total_ == 0 ? 0 : min_; }
  int64_t max() const { return total_ == 0 ? 0 : max_; }
  /// Exact mean of the recorded values [ns]; 0 when empty.
  double mean() const;

  /// Nearest-rank percentile [ns], p in [0, 100] (see the contract above); 0 when empty.
  /// @throws std::invalid_argument if p is outside [0, 100] or NaN.
  int64_t percentile(double p) const;

  /// Adds every count of `other` (which may be *this) to this histogram. Never allocates.
  /// @throws std::invalid_argument if the two were built with different arguments.
  void merge(const LatencyHistogram& other);

  /// Back to empty (all counters included), keeping the memory.
  void reset();

  int64_t highestTrackable() const { return highest_trackable_; }
  int significantDigits() const { return significant_digits_; }
  /// Number of sub-bucket counters (fixed at construction).
  std::size_t bucketCount() const { return counts_.size(); }
  /// Bytes held by this object, the counters' allocated capacity included.
  std::size_t memoryBytes() const { return sizeof(*this) + counts_.capacity() * sizeof(uint64_t); }

 private:
  std::size_t indexOf(int64_t value) const {
    // Bucket: how many doublings above the first 2^k values; sub-bucket: the top k bits.
    const int bucket =
        leading_zero_count_base_ - __builtin_clzll(static_cast<uint64_t>(value | sub_bucket_mask_));
    const int64_t sub_bucket = value >> bucket;
    return static_cast<std::size_t>(
        ((static_cast<int64_t>(bucket) + 1) << sub_bucket_half_count_magnitude_) +
        (sub_bucket - sub_bucket_half_count_));
  }
  /// Largest value that maps to counter `index`.
  int64_t highestEquivalentAt(std::size_t index) const;

  int64_t highest_trackable_;
  int significant_digits_;
  int sub_bucket_half_count_magnitude_;  // k - 1
  int64_t sub_bucket_half_count_;        // 2^(k-1)
  int64_t sub_bucket_mask_;              // 2^k - 1
  int leading_zero_count_base_;          // 64 - k
  std::vector<uint64_t> counts_;         // sized once in the constructor

  uint64_t total_ = 0;
  uint64_t overflow_ = 0;
  uint64_t rejected_ = 0;
  int64_t min_ = std::numeric_limits<int64_t>::max();
  int64_t max_ = 0;
  long double sum_ = 0.0L;  // 64-bit mantissa on x86-64: exact for sums below 2^64 ns
};

inline void LatencyHistogram::recordN(int64_t value_ns, uint64_t n) {
  if (n == 0) return;
  if (value_ns < 0) {
    rejected_ += n;
    return;
  }
  int64_t bucketed = value_ns;
  if (value_ns > highest_trackable_) {
    overflow_ += n;
    bucketed = highest_trackable_;
  }
  counts_[indexOf(bucketed)] += n;
  total_ += n;
  sum_ += static_cast<long double>(value_ns) * static_cast<long double>(n);
  if (value_ns < min_) min_ = value_ns;
  if (value_ns > max_) max_ = value_ns;
}

/// The usual latency report of one histogram [ns].
struct Summary {
  uint64_t count = 0;
  int64_t p50 = 0;
  int64_t p90 = 0;
  int64_t p99 = 0;
  int64_t p999 = 0;
  int64_t max = 0;
  int64_t min = 0;
  double mean = 0.0;
  uint64_t overflow_count = 0;  ///< see LatencyHistogram::overflowCount()
  uint64_t rejected_count = 0;  ///< see LatencyHistogram::rejectedCount()
};

/// All zeros for an empty histogram.
Summary summarize(const LatencyHistogram& histogram);

}  // namespace quad::stats
