#include "common/impair/impairment.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace quad::impair {
namespace {

constexpr double kPi = 3.14159265358979323846;

// False for NaN.
bool in(double v, double lo, double hi) {
  return v >= lo && v <= hi;
}

/// Quantile of the truncated Pareto on [min, max], u in [0, 1].
double paretoQuantile(const JitterConfig& j, double u) {
  if (j.spike_max_ms <= j.spike_min_ms) return j.spike_min_ms;
  const double tail = 1.0 - std::pow(j.spike_min_ms / j.spike_max_ms, j.spike_alpha);
  return j.spike_min_ms / std::pow(1.0 - u * tail, 1.0 / j.spike_alpha);
}

/// Standard normal quantile by bisection on Phi(x) = erfc(-x / sqrt 2) / 2 (tests and docs only).
double normalQuantile(double q) {
  double lo = -40.0, hi = 40.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(-mid / std::sqrt(2.0)) < q ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double clampDelay(double ms) {
  return std::clamp(ms, 0.0, kMaxDelayMs);
}

}  // namespace

std::string checkImpairment(const ImpairmentConfig& c) {
  if (!in(c.fixed_delay_ms, 0.0, 10000.0)) return "fixed_delay_ms must be in [0, 10000]";
  const JitterConfig& j = c.jitter;
  switch (j.kind) {
    case JitterKind::kNone: break;
    case JitterKind::kUniform:
      if (!in(j.uniform_width_ms, 0.0, 10000.0)) return "uniform_width_ms must be in [0, 10000]";
      break;
    case JitterKind::kNormal:
      if (!in(j.normal_stddev_ms, 0.0, 10000.0)) return "normal_stddev_ms must be in [0, 10000]";
      break;
    case JitterKind::kSpikes:
      if (!in(j.spike_probability, 0.0, 1.0)) return "spike_probability must be in [0, 1]";
      if (!(j.spike_min_ms > 0.0 && j.spike_min_ms <= 10000.0)) {
        return "spike_min_ms must be in (0, 10000]";
      }
      if (!in(j.spike_max_ms, j.spike_min_ms, 10000.0)) {
        return "spike_max_ms must be in [spike_min_ms, 10000]";
      }
      if (!(j.spike_alpha > 0.0 && j.spike_alpha <= 10.0)) return "spike_alpha must be in (0, 10]";
      break;
  }
  const LossConfig& l = c.loss;
  switch (l.kind) {
    case LossKind::kNone: break;
    case LossKind::kIndependent:
      if (!in(l.probability, 0.0, 1.0)) return "loss probability must be in [0, 1]";
      break;
    case LossKind::kGilbertElliott:
      if (!in(l.p_good_to_bad, 0.0, 1.0)) return "p_good_to_bad must be in [0, 1]";
      if (!(l.p_bad_to_good > 0.0 && l.p_bad_to_good <= 1.0)) {
        return "p_bad_to_good must be in (0, 1]";
      }
      if (!in(l.loss_good, 0.0, 1.0)) return "loss_good must be in [0, 1]";
      if (!in(l.loss_bad, 0.0, 1.0)) return "loss_bad must be in [0, 1]";
      break;
  }
  if (c.max_queue < 1) return "max_queue must be >= 1";
  return "";
}

double gilbertElliottBadProbability(const LossConfig& c) {
  return c.p_good_to_bad / (c.p_good_to_bad + c.p_bad_to_good);
}

double gilbertElliottLossRate(const LossConfig& c) {
  const double bad = gilbertElliottBadProbability(c);
  return (1.0 - bad) * c.loss_good + bad * c.loss_bad;
}

double delayQuantileMs(const ImpairmentConfig& c, double q) {
  const JitterConfig& j = c.jitter;
  switch (j.kind) {
    case JitterKind::kNone: return clampDelay(c.fixed_delay_ms);
    case JitterKind::kUniform: return clampDelay(c.fixed_delay_ms + q * j.uniform_width_ms);
    case JitterKind::kNormal:
      if (j.normal_stddev_ms == 0.0) return clampDelay(c.fixed_delay_ms);
      return clampDelay(c.fixed_delay_ms + j.normal_stddev_ms * normalQuantile(q));
    case JitterKind::kSpikes: {
      const double calm = 1.0 - j.spike_probability;
      if (q <= calm) return clampDelay(c.fixed_delay_ms);
      return clampDelay(c.fixed_delay_ms + paretoQuantile(j, (q - calm) / j.spike_probability));
    }
  }
  return clampDelay(c.fixed_delay_ms);
}

Impairment::Impairment(const ImpairmentConfig& c, uint64_t seed, uint64_t stream) : config_(c) {
  if (const std::string e = checkImpairment(c); !e.empty()) {
    throw std::invalid_argument("Impairment: " + e);
  }
  // One seed_seq per generator: distinct, well-mixed states for (seed, stream, purpose).
  const auto lo = [](uint64_t v) { return static_cast<uint32_t>(v); };
  const auto hi = [](uint64_t v) { return static_cast<uint32_t>(v >> 32); };
  std::seed_seq loss_seq{lo(seed), hi(seed), lo(stream), hi(stream), 0u};
  std::seed_seq delay_seq{lo(seed), hi(seed), lo(stream), hi(stream), 1u};
  loss_rng_.seed(loss_seq);
  delay_rng_.seed(delay_seq);
}

double Impairment::uniform01(std::mt19937_64& g) {
  return static_cast<double>(g() >> 11) * 0x1.0p-53;
}

double Impairment::standardNormal() {
  if (have_spare_normal_) {
    have_spare_normal_ = false;
    return spare_normal_;
  }
  const double u1 = 1.0 - uniform01(delay_rng_);  // (0, 1]: log is finite
  const double u2 = uniform01(delay_rng_);
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_normal_ = r * std::sin(2.0 * kPi * u2);
  have_spare_normal_ = true;
  return r * std::cos(2.0 * kPi * u2);
}

bool Impairment::drawLoss() {
  const LossConfig& l = config_.loss;
  switch (l.kind) {
    case LossKind::kNone: return false;
    case LossKind::kIndependent: return uniform01(loss_rng_) < l.probability;
    case LossKind::kGilbertElliott: {
      const bool lost = uniform01(loss_rng_) < (bad_ ? l.loss_bad : l.loss_good);
      const double u = uniform01(loss_rng_);
      bad_ = bad_ ? !(u < l.p_bad_to_good) : u < l.p_good_to_bad;
      return lost;
    }
  }
  return false;
}

double Impairment::drawDelayMs() {
  const JitterConfig& j = config_.jitter;
  double jitter = 0.0;
  switch (j.kind) {
    case JitterKind::kNone: break;
    case JitterKind::kUniform: jitter = uniform01(delay_rng_) * j.uniform_width_ms; break;
    case JitterKind::kNormal: jitter = j.normal_stddev_ms * standardNormal(); break;
    case JitterKind::kSpikes:
      // Two draws every sample, so the stream does not depend on which samples spiked.
      {
        const bool spike = uniform01(delay_rng_) < j.spike_probability;
        const double u = uniform01(delay_rng_);
        if (spike) jitter = paretoQuantile(j, u);
      }
      break;
  }
  return clampDelay(config_.fixed_delay_ms + jitter);
}

Decision Impairment::next(int64_t arrival_ns) {
  Decision d;
  d.lost = drawLoss();
  d.drawn_delay_ns = std::llround(drawDelayMs() * 1e6);
  if (d.lost) return d;
  d.release_ns = arrival_ns + d.drawn_delay_ns;
  if (config_.ordering == Ordering::kFifo && have_last_release_) {
    d.release_ns = std::max(d.release_ns, last_release_ns_);
  }
  have_last_release_ = true;
  last_release_ns_ = d.release_ns;
  return d;
}

}  // namespace quad::impair
