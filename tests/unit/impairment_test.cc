// Properties of the injected latency, jitter and loss (common/impair): seeded reproducibility,
// sample quantiles of each delay distribution against their theory, loss rate and burst length
// of the Gilbert-Elliott chain against theory, ordering, and the bounded delay line.

#include "common/impair/impairment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "common/impair/delay_line.h"

namespace quad::impair {
namespace {

constexpr int kDraws = 200000;

std::vector<double> drawDelays(const ImpairmentConfig& c, uint64_t seed = 7) {
  Impairment imp(c, seed, 0);
  std::vector<double> v(kDraws);
  for (double& d : v) d = imp.drawDelayMs();
  std::sort(v.begin(), v.end());
  return v;
}

double sampleQuantile(const std::vector<double>& sorted, double q) {
  const auto i = static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1));
  return sorted[i];
}

// The sample quantile of n draws has a standard error of sqrt(q (1 - q) / n) / f(x_q); with
// n = 200000 it is below 0.5 % of the quantiles checked here, so 2 % (plus 0.01 ms) is > 4 sigma.
void expectQuantiles(const ImpairmentConfig& c, const std::vector<double>& qs) {
  const std::vector<double> v = drawDelays(c);
  for (double q : qs) {
    const double theory = delayQuantileMs(c, q);
    EXPECT_NEAR(sampleQuantile(v, q), theory, 0.02 * theory + 0.01) << "q = " << q;
  }
}

TEST(Impairment, SameSeedGivesTheSameDecisionsAndOtherSeedsOthers) {
  ImpairmentConfig c;
  c.fixed_delay_ms = 1.0;
  c.jitter.kind = JitterKind::kNormal;
  c.jitter.normal_stddev_ms = 0.5;
  c.loss.kind = LossKind::kGilbertElliott;
  c.loss.p_good_to_bad = 0.05;
  c.loss.p_bad_to_good = 0.3;
  Impairment a(c, 42, 0), b(c, 42, 0), other_seed(c, 43, 0), other_stream(c, 42, 1);
  int differ_seed = 0, differ_stream = 0;
  for (int i = 0; i < 1000; ++i) {
    const int64_t t = int64_t{i} * 1'000'000;
    const Decision da = a.next(t), db = b.next(t);
    EXPECT_EQ(da.lost, db.lost);
    EXPECT_EQ(da.release_ns, db.release_ns);
    EXPECT_EQ(da.drawn_delay_ns, db.drawn_delay_ns);
    differ_seed += other_seed.next(t).drawn_delay_ns != da.drawn_delay_ns;
    differ_stream += other_stream.next(t).drawn_delay_ns != da.drawn_delay_ns;
  }
  EXPECT_GT(differ_seed, 990);
  EXPECT_GT(differ_stream, 990);
}

TEST(Impairment, LossDecisionsDoNotDependOnTheJitter) {
  ImpairmentConfig c;
  c.loss.kind = LossKind::kIndependent;
  c.loss.probability = 0.3;
  ImpairmentConfig jittery = c;
  jittery.jitter.kind = JitterKind::kNormal;
  jittery.jitter.normal_stddev_ms = 3.0;
  Impairment a(c, 5, 0), b(jittery, 5, 0);
  for (int i = 0; i < 1000; ++i) EXPECT_EQ(a.next(i).lost, b.next(i).lost);
}

TEST(Impairment, FixedDelayIsExact) {
  ImpairmentConfig c;
  c.fixed_delay_ms = 2.0;
  Impairment imp(c, 1, 0);
  for (int i = 0; i < 100; ++i) {
    const Decision d = imp.next(int64_t{i} * 1000);
    EXPECT_FALSE(d.lost);
    EXPECT_EQ(d.release_ns, int64_t{i} * 1000 + 2'000'000);
  }
}

TEST(Impairment, UniformJitterQuantilesMatchTheory) {
  ImpairmentConfig c;
  c.fixed_delay_ms = 1.0;
  c.jitter.kind = JitterKind::kUniform;
  c.jitter.uniform_width_ms = 4.0;
  expectQuantiles(c, {0.05, 0.25, 0.5, 0.75, 0.95, 0.99});
  const std::vector<double> v = drawDelays(c);
  EXPECT_GE(v.front(), 1.0);
  EXPECT_LT(v.back(), 5.0);
}

TEST(Impairment, NormalJitterQuantilesMatchTheoryAndAreClampedAtZero) {
  ImpairmentConfig c;
  c.fixed_delay_ms = 5.0;
  c.jitter.kind = JitterKind::kNormal;
  c.jitter.normal_stddev_ms = 1.0;
  expectQuantiles(c, {0.0228, 0.1587, 0.5, 0.8413, 0.9772});
  EXPECT_NEAR(delayQuantileMs(c, 0.8413), 6.0, 1e-3);  // the theory itself: mean + 1 sigma

  ImpairmentConfig wide = c;
  wide.fixed_delay_ms = 0.0;
  const std::vector<double> v = drawDelays(wide);
  EXPECT_EQ(v.front(), 0.0);  // half the draws are negative and clamped
  EXPECT_NEAR(sampleQuantile(v, 0.49), 0.0, 1e-12);
  EXPECT_NEAR(sampleQuantile(v, 0.8413), 1.0, 0.03);
}

TEST(Impairment, SpikeQuantilesMatchTheTruncatedPareto) {
  ImpairmentConfig c;
  c.fixed_delay_ms = 1.0;
  c.jitter.kind = JitterKind::kSpikes;
  c.jitter.spike_probability = 0.1;
  c.jitter.spike_min_ms = 2.0;
  c.jitter.spike_max_ms = 50.0;
  c.jitter.spike_alpha = 1.5;
  expectQuantiles(c, {0.5, 0.89, 0.92, 0.95, 0.99, 0.995});
  const std::vector<double> v = drawDelays(c);
  const double spikes =
      static_cast<double>(std::count_if(v.begin(), v.end(), [](double d) { return d > 1.0; }));
  EXPECT_NEAR(spikes / kDraws, 0.1, 0.004);  // 0.1 +- 6 sigma
  EXPECT_LE(v.back(), 51.0);
  // Heavy tail: the 99.9 % quantile is far beyond the 99 % one (a normal's would be 1.4x).
  EXPECT_GT(sampleQuantile(v, 0.999) - 1.0, 3.0 * (sampleQuantile(v, 0.99) - 1.0) / 1.5);
}

TEST(Impairment, IndependentLossRateMatchesTheProbability) {
  ImpairmentConfig c;
  c.loss.kind = LossKind::kIndependent;
  c.loss.probability = 0.05;
  Impairment imp(c, 3, 0);
  int lost = 0;
  for (int i = 0; i < kDraws; ++i) lost += imp.drawLoss();
  // sigma = sqrt(p (1 - p) / n) = 0.00049
  EXPECT_NEAR(static_cast<double>(lost) / kDraws, 0.05, 0.003);
}

TEST(Impairment, GilbertElliottLossRateAndBurstLengthMatchTheory) {
  ImpairmentConfig c;
  c.loss.kind = LossKind::kGilbertElliott;
  c.loss.p_good_to_bad = 0.01;
  c.loss.p_bad_to_good = 0.25;  // mean burst 4 samples
  Impairment imp(c, 11, 0);
  const int n = 1000000;
  int lost = 0, bursts = 0;
  bool previous = false;
  for (int i = 0; i < n; ++i) {
    const bool l = imp.drawLoss();
    lost += l;
    bursts += l && !previous;
    previous = l;
  }
  const double rate = static_cast<double>(lost) / n;
  EXPECT_NEAR(gilbertElliottLossRate(c.loss), 0.01 / 0.26, 1e-12);
  // Bursts are correlated: the rate's sigma is about sqrt(rate / n * (2 / r - 1)) = 0.0005.
  EXPECT_NEAR(rate, gilbertElliottLossRate(c.loss), 0.0035);
  // ~3800 bursts, geometric with mean 1 / r = 4 and standard deviation sqrt(1 - r) / r = 3.5:
  // the mean's sigma is 0.06.
  EXPECT_NEAR(static_cast<double>(lost) / bursts, 1.0 / c.loss.p_bad_to_good, 0.35);
}

TEST(Impairment, GilbertElliottWithLossInGoodStateMatchesTheRate) {
  ImpairmentConfig c;
  c.loss.kind = LossKind::kGilbertElliott;
  c.loss.p_good_to_bad = 0.02;
  c.loss.p_bad_to_good = 0.1;
  c.loss.loss_good = 0.01;
  c.loss.loss_bad = 0.5;
  Impairment imp(c, 12, 0);
  const int n = 1000000;
  int lost = 0;
  for (int i = 0; i < n; ++i) lost += imp.drawLoss();
  EXPECT_NEAR(static_cast<double>(lost) / n, gilbertElliottLossRate(c.loss), 0.006);
}

TEST(Impairment, ReleaseTimeOrderingReordersAndFifoKeepsArrivalOrder) {
  ImpairmentConfig c;
  c.fixed_delay_ms = 1.0;
  c.jitter.kind = JitterKind::kUniform;
  c.jitter.uniform_width_ms = 5.0;
  ImpairmentConfig fifo = c;
  fifo.ordering = Ordering::kFifo;
  Impairment by_time(c, 9, 0), in_order(fifo, 9, 0);
  int overtaken = 0;
  int64_t last_time = 0, last_fifo = 0;
  for (int i = 0; i < 10000; ++i) {
    const int64_t t = int64_t{i} * 1'000'000;  // 1 kHz
    const Decision a = by_time.next(t), b = in_order.next(t);
    EXPECT_EQ(a.drawn_delay_ns, b.drawn_delay_ns);
    EXPECT_EQ(a.release_ns, t + a.drawn_delay_ns);
    EXPECT_GE(b.release_ns, std::max(t + b.drawn_delay_ns, last_fifo));
    overtaken += a.release_ns < last_time;
    last_time = std::max(last_time, a.release_ns);
    last_fifo = b.release_ns;
  }
  EXPECT_GT(overtaken, 1000);  // 5 ms of jitter at 1 kHz: most samples overtake or are overtaken
}

TEST(Impairment, RejectsOutOfRangeConfigNamingTheField) {
  ImpairmentConfig c;
  c.fixed_delay_ms = -1.0;
  EXPECT_NE(checkImpairment(c).find("fixed_delay_ms"), std::string::npos);
  EXPECT_THROW(Impairment(c, 1, 0), std::invalid_argument);
  c.fixed_delay_ms = 0.0;
  c.jitter.kind = JitterKind::kSpikes;
  c.jitter.spike_probability = 0.1;
  c.jitter.spike_min_ms = 5.0;
  c.jitter.spike_max_ms = 1.0;
  EXPECT_NE(checkImpairment(c).find("spike_max_ms"), std::string::npos);
  c.jitter.kind = JitterKind::kNone;
  c.loss.kind = LossKind::kGilbertElliott;
  c.loss.p_bad_to_good = 0.0;
  EXPECT_NE(checkImpairment(c).find("p_bad_to_good"), std::string::npos);
  c.loss.p_bad_to_good = std::nan("");
  EXPECT_NE(checkImpairment(c).find("p_bad_to_good"), std::string::npos);
}

TEST(DelayLine, GivesSamplesBackEarliestReleaseFirstTiesInPushOrder) {
  DelayLine<int> line(8);
  EXPECT_TRUE(line.push(30, 1));
  EXPECT_TRUE(line.push(10, 2));
  EXPECT_TRUE(line.push(20, 3));
  EXPECT_TRUE(line.push(10, 4));
  std::vector<int> out;
  while (!line.empty()) {
    int v = 0;
    line.pop(&v);
    out.push_back(v);
  }
  EXPECT_EQ(out, (std::vector<int>{2, 4, 3, 1}));
}

TEST(DelayLine, RefusesBeyondItsCapacity) {
  DelayLine<int> line(2);
  EXPECT_TRUE(line.push(1, 1));
  EXPECT_TRUE(line.push(2, 2));
  EXPECT_FALSE(line.push(0, 3));
  EXPECT_EQ(line.size(), 2u);
  EXPECT_EQ(line.nextRelease(), 1);
  EXPECT_THROW(DelayLine<int>(0), std::invalid_argument);
}

}  // namespace
}  // namespace quad::impair
