#include "common/stats/clock_offset.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace quad::stats {
namespace {

constexpr int64_t kMs = 1'000'000;
constexpr int64_t kUs = 1'000;
// A Unix-epoch-sized time, so that the arithmetic meets stamps of the size the services send.
constexpr int64_t kEpoch = 1'798'000'000LL * 1'000'000'000LL;

// Clock B = (1 + drift) * clock A + offset, both in ns of "true" time = clock A.
struct TwoClocks {
  double offset_ns = 0;
  double drift = 0;  // dimensionless (1e-6 = 1 ppm)
  int64_t b(int64_t a_ns) const {
    return a_ns + static_cast<int64_t>(
                      std::llround(offset_ns + drift * static_cast<double>(a_ns - kEpoch)));
  }
  double offsetAt(int64_t a_ns) const {
    return offset_ns + drift * static_cast<double>(a_ns - kEpoch);
  }
};

// One exchange started at clock-A time t1 with the given one-way delays and B's hold time.
TimeExchange exchange(const TwoClocks& clocks, int64_t t1, int64_t forward, int64_t hold,
                      int64_t backward) {
  TimeExchange e;
  e.t1_ns = t1;
  e.t2_ns = clocks.b(t1 + forward);
  e.t3_ns = clocks.b(t1 + forward + hold);
  e.t4_ns = t1 + forward + hold + backward;
  return e;
}

TEST(ClockOffset, NoEstimateBeforeAnExchange) {
  ClockOffsetEstimator estimator;
  EXPECT_FALSE(estimator.estimate().valid);
  EXPECT_EQ(estimator.estimate().exchanges, 0u);
}

TEST(ClockOffset, TheTrueOffsetLiesWithinTheBoundWhateverTheDelays) {
  // 37 ms offset, one-way delays 40 us .. 2 ms drawn independently per direction (asymmetric),
  // 1 kHz for 10 s: after every exchange the truth lies within the bound of the estimate.
  const TwoClocks clocks{37.0 * kMs, 0.0};
  ClockOffsetEstimator estimator;
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int64_t> delay(40 * kUs, 2 * kMs);
  std::uniform_int_distribution<int64_t> hold(5 * kUs, 300 * kUs);
  for (int i = 0; i < 10'000; ++i) {
    const int64_t t1 = kEpoch + i * kMs;
    ASSERT_EQ(estimator.add(exchange(clocks, t1, delay(rng), hold(rng), delay(rng))),
              ExchangeVerdict::kAccepted);
    const ClockOffsetEstimate est = estimator.estimate();
    ASSERT_TRUE(est.valid);
    ASSERT_LE(std::abs(est.offset_ns - clocks.offset_ns), est.bound_ns + 1.0) << "exchange " << i;
  }
  const ClockOffsetEstimate est = estimator.estimate();
  // The minimum over 10 000 exchanges comes close to the smallest possible round trip (80 us).
  EXPECT_LT(est.bound_ns, 100.0 * kUs);
  EXPECT_EQ(est.exchanges, 10'000u);
}

TEST(ClockOffset, SymmetricDelaysGiveTheOffsetExactly) {
  const TwoClocks clocks{-12.5 * kMs, 0.0};
  ClockOffsetEstimator estimator;
  for (int i = 0; i < 100; ++i) {
    estimator.add(
        exchange(clocks, kEpoch + i * kMs, 150 * kUs + i * kUs, 20 * kUs, 150 * kUs + i * kUs));
  }
  const ClockOffsetEstimate est = estimator.estimate();
  EXPECT_NEAR(est.offset_ns, clocks.offset_ns, 1.0);
  EXPECT_NEAR(est.bound_ns, 150.0 * kUs, 1.0);  // the smallest round trip, 300 us, halved
  EXPECT_EQ(est.reference_ns, kEpoch);          // the exchange it came from
}

TEST(ClockOffset, OneWayDelaysPerDirectionDoNotDependOnTheOffset) {
  // The same exchanges seen with offset 0 and with 37 ms give the same one-way delays.
  for (const double offset : {0.0, 37.0 * kMs}) {
    const TwoClocks clocks{offset, 0.0};
    ClockOffsetEstimator estimator;
    for (int i = 0; i < 1'000; ++i) {
      estimator.add(exchange(clocks, kEpoch + i * kMs, 100 * kUs, 10 * kUs, 60 * kUs));
    }
    const ClockOffsetEstimate est = estimator.estimate();
    const TimeExchange e = exchange(clocks, kEpoch + 999 * kMs, 100 * kUs, 10 * kUs, 60 * kUs);
    const double forward = ClockOffsetEstimator::forwardDelayNs(e, est.offset_ns);
    const double backward = ClockOffsetEstimator::backwardDelayNs(e, est.offset_ns);
    // Asymmetric delays cannot be told apart from an offset: each direction is off by exactly
    // half the asymmetry (20 us), within the bound (80 us), and their sum is the round trip.
    EXPECT_NEAR(forward, 80.0 * kUs, 1.0) << "offset " << offset;
    EXPECT_NEAR(backward, 80.0 * kUs, 1.0) << "offset " << offset;
    EXPECT_LE(std::abs(forward - 100.0 * kUs), est.bound_ns);
    EXPECT_LE(std::abs(backward - 60.0 * kUs), est.bound_ns);
    EXPECT_NEAR(forward + backward, 160.0 * kUs, 1.0);
  }
}

TEST(ClockOffset, DriftIsTheSlopeOfTheBestOffsets) {
  // B gains 50 ppm on A: over 10 s of 1 kHz exchanges the offset moves 500 us.
  const TwoClocks clocks{5.0 * kMs, 50e-6};
  ClockOffsetEstimator estimator;
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<int64_t> delay(50 * kUs, 400 * kUs);
  for (int i = 0; i < 10'000; ++i) {
    estimator.add(exchange(clocks, kEpoch + i * kMs, delay(rng), 10 * kUs, delay(rng)));
  }
  const ClockOffsetEstimate est = estimator.estimate();
  ASSERT_TRUE(est.drift_valid);
  // Each sub-window's best offset is within its bound (<= ~50 us here) of the truth: over 10 s
  // the slope is within a few ppm.
  EXPECT_NEAR(est.drift_ppm, 50.0, 5.0);
  EXPECT_LE(std::abs(est.offset_ns - clocks.offsetAt(est.reference_ns)), est.bound_ns + 100.0);
}

TEST(ClockOffset, NoDriftFromOneSubwindow) {
  ClockOffsetEstimator estimator({1'000 * kMs, 10});
  for (int i = 0; i < 500; ++i) estimator.add(exchange({}, kEpoch + i * kMs, 100, 10, 100));
  EXPECT_TRUE(estimator.estimate().valid);
  EXPECT_FALSE(estimator.estimate().drift_valid);
  EXPECT_EQ(estimator.estimate().drift_ppm, 0.0);
}

TEST(ClockOffset, TheWindowForgetsOldExchanges) {
  // A very good exchange at the start, then only poor ones: once the window (4 x 100 ms) has
  // moved past it, the estimate comes from the poor ones.
  ClockOffsetEstimator estimator({100 * kMs, 4});
  const TwoClocks clocks{1.0 * kMs, 0.0};
  estimator.add(exchange(clocks, kEpoch, 10 * kUs, 0, 10 * kUs));
  for (int i = 1; i < 1'000; ++i) {
    estimator.add(exchange(clocks, kEpoch + i * kMs, 500 * kUs, 0, 500 * kUs));
    const ClockOffsetEstimate est = estimator.estimate();
    if (i < 400) {
      ASSERT_NEAR(est.bound_ns, 10.0 * kUs, 1.0) << i;
    } else {
      ASSERT_NEAR(est.bound_ns, 500.0 * kUs, 1.0) << i;
    }
  }
  EXPECT_EQ(estimator.estimate().exchanges, 400u);  // 4 sub-windows of 100 exchanges
  // An exchange older than the window is refused and changes nothing.
  EXPECT_EQ(estimator.add(exchange(clocks, kEpoch, 1, 0, 1)), ExchangeVerdict::kTooOld);
  EXPECT_EQ(estimator.rejected(ExchangeVerdict::kTooOld), 1u);
  EXPECT_NEAR(estimator.estimate().bound_ns, 500.0 * kUs, 1.0);
}

TEST(ClockOffset, ImpossibleExchangesAreRefusedAndCounted) {
  ClockOffsetEstimator estimator;
  TimeExchange back_in_time{kEpoch, kEpoch + 10, kEpoch + 20, kEpoch - 1};  // t4 < t1
  EXPECT_EQ(estimator.add(back_in_time), ExchangeVerdict::kNotCausal);
  TimeExchange answered_before_asked{kEpoch, kEpoch + 20, kEpoch + 10, kEpoch + 30};  // t3 < t2
  EXPECT_EQ(estimator.add(answered_before_asked), ExchangeVerdict::kNotCausal);
  TimeExchange held_too_long{kEpoch, kEpoch, kEpoch + 100, kEpoch + 50};  // B held > round trip
  EXPECT_EQ(estimator.add(held_too_long), ExchangeVerdict::kNotCausal);
  constexpr int64_t kMax = std::numeric_limits<int64_t>::max();
  constexpr int64_t kMin = std::numeric_limits<int64_t>::min();
  EXPECT_EQ(estimator.add({kMin, kMax, kMax, kMax}), ExchangeVerdict::kOverflow);
  EXPECT_EQ(estimator.add({kMin, 0, 0, kMax}), ExchangeVerdict::kOverflow);
  EXPECT_EQ(estimator.rejected(ExchangeVerdict::kNotCausal), 3u);
  EXPECT_EQ(estimator.rejected(ExchangeVerdict::kOverflow), 2u);
  EXPECT_FALSE(estimator.estimate().valid);
  // A zero round trip (B's stamps inside A's) is possible and bounds the offset exactly.
  EXPECT_EQ(estimator.add({kEpoch, kEpoch + 5, kEpoch + 5, kEpoch}), ExchangeVerdict::kAccepted);
  EXPECT_EQ(estimator.estimate().bound_ns, 0.0);
  EXPECT_EQ(estimator.estimate().offset_ns, 5.0);
}

TEST(ClockOffset, NegativeStampsFallInTheirOwnSubwindows) {
  // floor division: t1 = -1 belongs to sub-window -1, not 0.
  ClockOffsetEstimator estimator({10, 2});
  EXPECT_EQ(estimator.add({-1, 0, 0, 1}), ExchangeVerdict::kAccepted);
  EXPECT_EQ(estimator.add({9, 10, 10, 11}), ExchangeVerdict::kAccepted);
  EXPECT_EQ(estimator.estimate().exchanges, 2u);
  EXPECT_EQ(estimator.add({10, 11, 11, 12}), ExchangeVerdict::kAccepted);  // sub-window 1
  EXPECT_EQ(estimator.estimate().exchanges, 2u);  // sub-window -1 left the window
}

TEST(ClockOffset, OptionsOutsideTheirRangeAreRefusedByName) {
  try {
    ClockOffsetEstimator estimator({0, 10});
    FAIL() << "subwindow_ns 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("subwindow_ns = 0"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ClockOffsetEstimator({kMs, 1}), std::invalid_argument);
  EXPECT_THROW(ClockOffsetEstimator({kMs, ClockOffsetEstimator::kMaxSubwindows + 1}),
               std::invalid_argument);
  EXPECT_NO_THROW(ClockOffsetEstimator({kMs, ClockOffsetEstimator::kMaxSubwindows}));
}

TEST(OneWayLatency, TheSameFlightGivesTheSameFiguresWhateverTheClockOffset) {
  // One flight's delays, seen with clocks that agree and with B 37 ms ahead: the histograms of
  // both directions agree to the nanosecond, and each holds the truth within the bound.
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int64_t> forward(60 * kUs, 900 * kUs);
  std::uniform_int_distribution<int64_t> backward(40 * kUs, 700 * kUs);
  std::vector<std::array<int64_t, 2>> delays(5'000);
  for (auto& d : delays) d = {forward(rng), backward(rng)};
  OneWayLatency same(ClockOffsetOptions{}), shifted(ClockOffsetOptions{});
  const TwoClocks agree{0.0, 0.0}, ahead{37.0 * kMs, 0.0};
  for (std::size_t i = 0; i < delays.size(); ++i) {
    const int64_t t1 = kEpoch + static_cast<int64_t>(i) * kMs;
    ASSERT_EQ(same.add(exchange(agree, t1, delays[i][0], 30 * kUs, delays[i][1])),
              ExchangeVerdict::kAccepted);
    ASSERT_EQ(shifted.add(exchange(ahead, t1, delays[i][0], 30 * kUs, delays[i][1])),
              ExchangeVerdict::kAccepted);
  }
  for (const double p : {0.0, 50.0, 99.0, 100.0}) {
    EXPECT_EQ(same.forward().percentile(p), shifted.forward().percentile(p)) << p;
    EXPECT_EQ(same.backward().percentile(p), shifted.backward().percentile(p)) << p;
  }
  // A corrected delay can come out negative (a short one whose exchange is more asymmetric than
  // the best one): counted, not recorded. Here a handful.
  EXPECT_EQ(shifted.forward().count() + shifted.forward().rejectedCount(), delays.size());
  EXPECT_EQ(shifted.backward().count() + shifted.backward().rejectedCount(), delays.size());
  EXPECT_LT(shifted.forward().rejectedCount() + shifted.backward().rejectedCount(), 50u);
  EXPECT_NEAR(shifted.clock().estimate().offset_ns, 37.0 * kMs,
              shifted.clock().estimate().bound_ns);
  // The median of each direction is within the largest bound used of the true median (plus the
  // histogram's 0.1 % resolution).
  std::vector<double> f, b;
  for (const auto& d : delays) {
    f.push_back(static_cast<double>(d[0]));
    b.push_back(static_cast<double>(d[1]));
  }
  std::nth_element(f.begin(), f.begin() + static_cast<long>(f.size() / 2), f.end());
  std::nth_element(b.begin(), b.begin() + static_cast<long>(b.size() / 2), b.end());
  const double bound = shifted.largestBoundUsedNs();
  const double f50 = f[f.size() / 2], b50 = b[b.size() / 2];
  EXPECT_LE(std::abs(static_cast<double>(shifted.forward().percentile(50)) - f50),
            bound + 1e-3 * f50);
  EXPECT_LE(std::abs(static_cast<double>(shifted.backward().percentile(50)) - b50),
            bound + 1e-3 * b50);
}

TEST(OneWayLatency, HostileStampsAreCountedNeverRecordedAsTimes) {
  OneWayLatency latency;
  constexpr int64_t kHuge = std::numeric_limits<int64_t>::max() / 2;
  // A causal exchange whose B stamps put the offset at about +2^62 ns...
  ASSERT_EQ(latency.add({0, kHuge, kHuge, 10}), ExchangeVerdict::kAccepted);
  // ...then one whose B stamps put it at about -2^62: corrected with the first estimate (the
  // smaller round trip), its forward delay is about -2^63 (refused) and its backward delay
  // about +2^63 (cut and counted as an overflow).
  ASSERT_EQ(latency.add({100, -kHuge + 1000, -kHuge + 1000, 200}), ExchangeVerdict::kAccepted);
  EXPECT_EQ(latency.forward().rejectedCount() + latency.backward().rejectedCount(), 1u);
  EXPECT_EQ(latency.backward().overflowCount(), 1u);
  EXPECT_EQ(latency.add({0, 0, 0, -1}), ExchangeVerdict::kNotCausal);
  EXPECT_EQ(latency.forward().count() + latency.forward().rejectedCount(), 2u);
}

}  // namespace
}  // namespace quad::stats
