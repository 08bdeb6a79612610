// Tests of the latency histogram: percentiles against the exact nearest-rank percentile of the
// recorded data (relative error bound, one-sided), monotonicity, exact min/max/mean, merge,
// overflow and rejection accounting, reset, the empty histogram, and fixed memory.
#include "common/stats/histogram.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <vector>

namespace quad::stats {
namespace {

using ::testing::HasSubstr;

/// Nearest-rank percentile of `sorted`: the value of rank ceil(p / 100 * n), at least 1.
int64_t exactPercentile(const std::vector<int64_t>& sorted, double p) {
  const double rank = std::ceil(p * static_cast<double>(sorted.size()) / 100.0);
  const std::size_t r = rank < 1.0 ? 1 : static_cast<std::size_t>(rank);
  return sorted[std::min(r, sorted.size()) - 1];
}

std::vector<double> percentilesToCheck(std::mt19937_64& rng) {
  std::vector<double> ps = {0.0,  0.001, 0.1,  1.0,  10.0,  25.0,   50.0,
                            75.0, 90.0,  99.0, 99.9, 99.99, 99.999, 100.0};
  std::uniform_real_distribution<double> any(0.0, 100.0);
  for (int i = 0; i < 200; ++i) ps.push_back(any(rng));
  return ps;
}

/// Records `values` and checks every percentile against the exact one:
/// exact <= reported <= exact * (1 + 10^-digits).
void expectWithinBound(const std::vector<int64_t>& values, int digits, std::mt19937_64& rng) {
  LatencyHistogram h(LatencyHistogram::kDefaultHighestTrackableNs, digits);
  for (int64_t v : values) h.record(v);
  std::vector<int64_t> sorted = values;
  std::sort(sorted.begin(), sorted.end());
  const double bound = std::pow(10.0, -digits);
  double worst = 0.0;
  for (double p : percentilesToCheck(rng)) {
    const int64_t exact = exactPercentile(sorted, p);
    const int64_t got = h.percentile(p);
    ASSERT_GE(got, exact) << "p=" << p;
    const double rel = exact == 0 ? static_cast<double>(got)
                                  : static_cast<double>(got - exact) / static_cast<double>(exact);
    ASSERT_LE(rel, bound) << "p=" << p << " exact=" << exact << " got=" << got;
    worst = std::max(worst, rel);
  }
  EXPECT_GT(worst, 0.0) << "data too easy: every percentile was exact";
}

std::vector<int64_t> uniformValues(std::mt19937_64& rng, int64_t lo, int64_t hi, int n) {
  std::uniform_int_distribution<int64_t> dist(lo, hi);
  std::vector<int64_t> v(static_cast<std::size_t>(n));
  for (auto& x : v) x = dist(rng);
  return v;
}

/// Heavy tail: median 100 us, a few values around seconds.
std::vector<int64_t> lognormalValues(std::mt19937_64& rng, int n) {
  std::lognormal_distribution<double> dist(std::log(1e5), 2.0);
  std::vector<int64_t> v(static_cast<std::size_t>(n));
  for (auto& x : v) {
    x = std::min(static_cast<int64_t>(dist(rng)), LatencyHistogram::kDefaultHighestTrackableNs);
  }
  return v;
}

TEST(LatencyHistogram, PercentilesWithinRelativeErrorOfExactOnUniformData) {
  std::mt19937_64 rng(1);
  expectWithinBound(uniformValues(rng, 0, 1'000'000'000, 100'000), 3, rng);
  expectWithinBound(uniformValues(rng, 1'000, 5'000'000, 100'000), 3, rng);
}

TEST(LatencyHistogram, PercentilesWithinRelativeErrorOfExactOnHeavyTailedData) {
  std::mt19937_64 rng(2);
  expectWithinBound(lognormalValues(rng, 200'000), 3, rng);
}

TEST(LatencyHistogram, ErrorBoundFollowsSignificantDigits) {
  std::mt19937_64 rng(3);
  for (int digits : {1, 2, 4}) {
    SCOPED_TRACE(digits);
    expectWithinBound(lognormalValues(rng, 50'000), digits, rng);
  }
}

TEST(LatencyHistogram, SmallValuesAreExact) {
  // Below 2^k (2048 with 3 digits) every sub-bucket is 1 ns wide.
  std::mt19937_64 rng(4);
  const auto values = uniformValues(rng, 0, 2047, 10'000);
  LatencyHistogram h;
  for (int64_t v : values) h.record(v);
  auto sorted = values;
  std::sort(sorted.begin(), sorted.end());
  for (double p : percentilesToCheck(rng)) EXPECT_EQ(h.percentile(p), exactPercentile(sorted, p));
}

TEST(LatencyHistogram, PercentilesAreMonotoneInP) {
  std::mt19937_64 rng(5);
  LatencyHistogram h;
  for (int64_t v : lognormalValues(rng, 50'000)) h.record(v);
  int64_t previous = h.percentile(0.0);
  for (int i = 1; i <= 10'000; ++i) {
    const int64_t current = h.percentile(i / 100.0);
    ASSERT_GE(current, previous) << "p=" << i / 100.0;
    previous = current;
  }
}

TEST(LatencyHistogram, MinMaxAndMeanAreExact) {
  std::mt19937_64 rng(6);
  const auto values = lognormalValues(rng, 100'000);
  LatencyHistogram h;
  for (int64_t v : values) h.record(v);
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  EXPECT_EQ(h.count(), values.size());
  EXPECT_EQ(h.min(), *lo);
  EXPECT_EQ(h.max(), *hi);
  EXPECT_EQ(h.percentile(0.0), *lo);
  EXPECT_EQ(h.percentile(100.0), *hi);
  const long double sum = std::accumulate(values.begin(), values.end(), 0.0L);
  EXPECT_DOUBLE_EQ(h.mean(), static_cast<double>(sum / values.size()));
}

TEST(LatencyHistogram, RecordNEqualsRepeatedRecord) {
  LatencyHistogram a, b;
  for (int i = 0; i < 1000; ++i) a.record(123'456);
  a.record(7);
  b.recordN(123'456, 1000);
  b.recordN(7, 1);
  b.recordN(99, 0);  // no-op
  EXPECT_EQ(a.count(), b.count());
  EXPECT_EQ(a.min(), b.min());
  EXPECT_DOUBLE_EQ(a.mean(), b.mean());
  for (double p : {0.0, 0.05, 0.1, 0.2, 50.0, 100.0}) EXPECT_EQ(a.percentile(p), b.percentile(p));
}

TEST(LatencyHistogram, MergeEqualsRecordingBoth) {
  std::mt19937_64 rng(7);
  const auto first = lognormalValues(rng, 30'000);
  const auto second = uniformValues(rng, 0, 50'000'000, 20'000);
  LatencyHistogram a, b, both;
  for (int64_t v : first) a.record(v);
  for (int64_t v : second) b.record(v);
  for (int64_t v : first) both.record(v);
  for (int64_t v : second) both.record(v);
  a.record(-5);
  both.record(-5);
  b.record(LatencyHistogram::kDefaultHighestTrackableNs + 1);
  both.record(LatencyHistogram::kDefaultHighestTrackableNs + 1);

  a.merge(b);
  EXPECT_EQ(a.count(), both.count());
  EXPECT_EQ(a.min(), both.min());
  EXPECT_EQ(a.max(), both.max());
  EXPECT_DOUBLE_EQ(a.mean(), both.mean());
  EXPECT_EQ(a.overflowCount(), 1u);
  EXPECT_EQ(a.rejectedCount(), 1u);
  for (int i = 0; i <= 1000; ++i) ASSERT_EQ(a.percentile(i / 10.0), both.percentile(i / 10.0));
}

TEST(LatencyHistogram, MergeWithEmptyAndWithItself) {
  LatencyHistogram a, empty;
  a.record(10);
  a.record(1000);
  a.merge(empty);
  EXPECT_EQ(a.count(), 2u);
  EXPECT_EQ(a.min(), 10);
  EXPECT_EQ(a.max(), 1000);
  empty.merge(a);
  EXPECT_EQ(empty.min(), 10);
  a.merge(a);
  EXPECT_EQ(a.count(), 4u);
  EXPECT_EQ(a.percentile(50.0), 10);
  EXPECT_EQ(a.percentile(51.0), 1000);
}

TEST(LatencyHistogram, MergeThrowsWhenLayoutsDiffer) {
  LatencyHistogram a(1'000'000, 3);
  const LatencyHistogram other_range(2'000'000, 3), other_digits(1'000'000, 2);
  EXPECT_THROW(a.merge(other_range), std::invalid_argument);
  try {
    a.merge(other_digits);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("significant_digits 3 vs 2"));
  }
  EXPECT_EQ(a.count(), 0u);
}

TEST(LatencyHistogram, OverflowIsClampedIntoTopBucketAndCounted) {
  LatencyHistogram h(1'000'000);
  h.record(1'000'000);  // the highest trackable value itself is no overflow
  EXPECT_EQ(h.overflowCount(), 0u);
  h.record(5'000'000);
  h.recordN(std::numeric_limits<int64_t>::max(), 2);
  EXPECT_EQ(h.count(), 4u);
  EXPECT_EQ(h.overflowCount(), 3u);
  EXPECT_EQ(h.max(), std::numeric_limits<int64_t>::max());  // exact, not clamped
  // The overflowed values sit in the top bucket, at 1e6 within the relative error.
  EXPECT_GE(h.percentile(50.0), 1'000'000);
  EXPECT_LE(h.percentile(50.0), 1'001'000);
  EXPECT_EQ(h.percentile(100.0), std::numeric_limits<int64_t>::max());
}

TEST(LatencyHistogram, NegativeValuesAreRejectedAndCounted) {
  LatencyHistogram h;
  h.record(-1);
  h.recordN(std::numeric_limits<int64_t>::min(), 3);
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.rejectedCount(), 4u);
  EXPECT_EQ(h.min(), 0);
  h.record(42);
  EXPECT_EQ(h.count(), 1u);
  EXPECT_EQ(h.min(), 42);
  EXPECT_EQ(h.percentile(0.0), 42);
}

TEST(LatencyHistogram, ResetEmptiesEverythingAndKeepsWorking) {
  LatencyHistogram h;
  for (int64_t v : {5, 500, 50'000'000}) h.record(v);
  h.record(-1);
  h.record(LatencyHistogram::kDefaultHighestTrackableNs * 2);
  h.reset();
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.overflowCount(), 0u);
  EXPECT_EQ(h.rejectedCount(), 0u);
  EXPECT_EQ(h.min(), 0);
  EXPECT_EQ(h.max(), 0);
  EXPECT_EQ(h.mean(), 0.0);
  EXPECT_EQ(h.percentile(99.0), 0);
  h.record(77);
  EXPECT_EQ(h.min(), 77);
  EXPECT_EQ(h.max(), 77);
  EXPECT_EQ(h.percentile(50.0), 77);
}

TEST(LatencyHistogram, EmptyHistogramReportsZeros) {
  const LatencyHistogram h;
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.min(), 0);
  EXPECT_EQ(h.max(), 0);
  EXPECT_EQ(h.mean(), 0.0);
  for (double p : {0.0, 50.0, 100.0}) EXPECT_EQ(h.percentile(p), 0);
  const Summary s = summarize(h);
  EXPECT_EQ(s.count, 0u);
  EXPECT_EQ(s.p50, 0);
  EXPECT_EQ(s.p999, 0);
  EXPECT_EQ(s.max, 0);
  EXPECT_EQ(s.min, 0);
  EXPECT_EQ(s.mean, 0.0);
}

TEST(LatencyHistogram, PercentileThrowsOutsideZeroToHundred) {
  LatencyHistogram h;
  h.record(1);
  for (double p : {-0.001, 100.001, -1e300, std::numeric_limits<double>::infinity(),
                   std::numeric_limits<double>::quiet_NaN()}) {
    EXPECT_THROW(h.percentile(p), std::invalid_argument) << p;
  }
  EXPECT_THROW(LatencyHistogram().percentile(101.0), std::invalid_argument);  // also when empty
}

TEST(LatencyHistogram, ConstructorThrowsOnBadArguments) {
  EXPECT_THROW(LatencyHistogram(1), std::invalid_argument);
  EXPECT_THROW(LatencyHistogram(-10), std::invalid_argument);
  EXPECT_THROW(LatencyHistogram(1'000, 0), std::invalid_argument);
  EXPECT_THROW(LatencyHistogram(1'000, 6), std::invalid_argument);
  try {
    LatencyHistogram bad(1'000, 9);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("significant_digits must be in [1, 5] (got 9)"));
  }
  // The extremes of the range are valid.
  const LatencyHistogram tiny(2, 1);
  LatencyHistogram huge(std::numeric_limits<int64_t>::max(), 3);
  huge.record(std::numeric_limits<int64_t>::max());
  EXPECT_EQ(huge.overflowCount(), 0u);
  EXPECT_EQ(huge.percentile(50.0), std::numeric_limits<int64_t>::max());
  EXPECT_GT(tiny.bucketCount(), 0u);
}

TEST(LatencyHistogram, SummaryMatchesQueries) {
  std::mt19937_64 rng(8);
  LatencyHistogram h;
  for (int64_t v : lognormalValues(rng, 10'000)) h.record(v);
  h.record(-3);
  const Summary s = summarize(h);
  EXPECT_EQ(s.count, h.count());
  EXPECT_EQ(s.p50, h.percentile(50.0));
  EXPECT_EQ(s.p90, h.percentile(90.0));
  EXPECT_EQ(s.p99, h.percentile(99.0));
  EXPECT_EQ(s.p999, h.percentile(99.9));
  EXPECT_EQ(s.max, h.max());
  EXPECT_EQ(s.min, h.min());
  EXPECT_EQ(s.mean, h.mean());
  EXPECT_EQ(s.rejected_count, 1u);
  EXPECT_LE(s.min, s.p50);
  EXPECT_LE(s.p50, s.p90);
  EXPECT_LE(s.p90, s.p99);
  EXPECT_LE(s.p99, s.p999);
  EXPECT_LE(s.p999, s.max);
}

TEST(LatencyHistogram, MemoryIsFixedAtConstruction) {
  LatencyHistogram h;
  const std::size_t bytes = h.memoryBytes();
  const std::size_t buckets = h.bucketCount();
  // 10 s at 3 digits: 25 buckets of 1024 counters, about 200 KiB.
  EXPECT_LE(bytes, std::size_t{256} * 1024);
  std::mt19937_64 rng(9);
  std::lognormal_distribution<double> dist(std::log(1e5), 3.0);
  for (int i = 0; i < 1'000'000; ++i) h.record(static_cast<int64_t>(dist(rng)));
  h.record(-1);
  h.record(std::numeric_limits<int64_t>::max());
  EXPECT_EQ(h.memoryBytes(), bytes);
  EXPECT_EQ(h.bucketCount(), buckets);
  LatencyHistogram other;
  other.record(1);
  h.merge(other);
  h.reset();
  EXPECT_EQ(h.memoryBytes(), bytes);
}

}  // namespace
}  // namespace quad::stats
