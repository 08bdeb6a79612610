#include "common/stats/histogram.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace quad::stats {

LatencyHistogram::LatencyHistogram(int64_t highest_trackable_ns, int significant_digits)
    : highest_trackable_(highest_trackable_ns), significant_digits_(significant_digits) {
  if (highest_trackable_ns < 2) {
    throw std::invalid_argument("LatencyHistogram: highest_trackable_ns must be >= 2 (got " +
                                std::to_string(highest_trackable_ns) + ")");
  }
  if (significant_digits < kMinSignificantDigits || significant_digits > kMaxSignificantDigits) {
    throw std::invalid_argument("LatencyHistogram: significant_digits must be in [" +
                                std::to_string(kMinSignificantDigits) + ", " +
                                std::to_string(kMaxSignificantDigits) + "] (got " +
                                std::to_string(significant_digits) + ")");
  }
  // 2^k sub-buckets per bucket, 2^k >= 2 * 10^digits: the upper half of each bucket (where every
  // bucket but the first lives) then has >= 10^digits sub-buckets per doubling.
  int64_t single_unit_range = 2;
  for (int d = 0; d < significant_digits; ++d) single_unit_range *= 10;
  int k = 0;
  while ((int64_t{1} << k) < single_unit_range) ++k;
  sub_bucket_half_count_magnitude_ = k - 1;
  sub_bucket_half_count_ = int64_t{1} << (k - 1);
  sub_bucket_mask_ = (int64_t{1} << k) - 1;
  leading_zero_count_base_ = 64 - k;

  // Buckets needed so that the last one covers highest_trackable_ns (without overflowing int64).
  int64_t smallest_untrackable = int64_t{1} << k;
  int64_t buckets = 1;
  while (smallest_untrackable <= highest_trackable_ns) {
    if (smallest_untrackable > std::numeric_limits<int64_t>::max() / 2) {
      ++buckets;
      break;
    }
    smallest_untrackable <<= 1;
    ++buckets;
  }
  counts_.assign(static_cast<std::size_t>((buckets + 1) * sub_bucket_half_count_), 0);
}

int64_t LatencyHistogram::highestEquivalentAt(std::size_t index) const {
  int64_t bucket = (static_cast<int64_t>(index) >> sub_bucket_half_count_magnitude_) - 1;
  int64_t sub_bucket =
      (static_cast<int64_t>(index) & (sub_bucket_half_count_ - 1)) + sub_bucket_half_count_;
  if (bucket < 0) {
    sub_bucket -= sub_bucket_half_count_;
    bucket = 0;
  }
  const int64_t lowest = sub_bucket << bucket;
  return lowest + ((int64_t{1} << bucket) - 1);
}

double LatencyHistogram::mean() const {
  if (total_ == 0) return 0.0;
  return static_cast<double>(sum_ / static_cast<long double>(total_));
}

int64_t LatencyHistogram::percentile(double p) const {
  if (!(p >= 0.0 && p <= 100.0)) {
    throw std::invalid_argument("LatencyHistogram::percentile: p must be in [0, 100] (got " +
                                std::to_string(p) + ")");
  }
  if (total_ == 0) return 0;
  // p * n first: exact for the usual p (99.9 * 1e5 rounds to 9990000, 99.9 / 100 does not).
  const double rank_real = std::ceil(p * static_cast<double>(total_) / 100.0);
  uint64_t rank = rank_real < 1.0 ? 1 : static_cast<uint64_t>(rank_real);
  // The extreme ranks are the exact, separately tracked min and max.
  if (rank == 1) return min_;
  if (rank >= total_) return max_;
  uint64_t cumulative = 0;
  for (std::size_t i = 0; i < counts_.size(); ++i) {
    cumulative += counts_[i];
    if (cumulative >= rank) return std::clamp(highestEquivalentAt(i), min_, max_);
  }
  return max_;  // not reached: the counts add up to total_
}

void LatencyHistogram::merge(const LatencyHistogram& other) {
  if (other.highest_trackable_ != highest_trackable_ ||
      other.significant_digits_ != significant_digits_) {
    throw std::invalid_argument("LatencyHistogram::merge: layouts differ (highest_trackable_ns " +
                                std::to_string(highest_trackable_) + " vs " +
                                std::to_string(other.highest_trackable_) + ", significant_digits " +
                                std::to_string(significant_digits_) + " vs " +
                                std::to_string(other.significant_digits_) + ")");
  }
  for (std::size_t i = 0; i < counts_.size(); ++i) counts_[i] += other.counts_[i];
  if (other.total_ > 0) {
    min_ = std::min(min_, other.min_);
    max_ = std::max(max_, other.max_);
  }
  total_ += other.total_;
  overflow_ += other.overflow_;
  rejected_ += other.rejected_;
  sum_ += other.sum_;
}

void LatencyHistogram::reset() {
  std::fill(counts_.begin(), counts_.end(), 0);
  total_ = 0;
  overflow_ = 0;
  rejected_ = 0;
  min_ = std::numeric_limits<int64_t>::max();
  max_ = 0;
  sum_ = 0.0L;
}

Summary summarize(const LatencyHistogram& histogram) {
  Summary s;
  s.count = histogram.count();
  s.p50 = histogram.percentile(50.0);
  s.p90 = histogram.percentile(90.0);
  s.p99 = histogram.percentile(99.0);
  s.p999 = histogram.percentile(99.9);
  s.max = histogram.max();
  s.min = histogram.min();
  s.mean = histogram.mean();
  s.overflow_count = histogram.overflowCount();
  s.rejected_count = histogram.rejectedCount();
  return s;
}

}  // namespace quad::stats
