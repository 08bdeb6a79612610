#pragma once

// Injected latency, jitter and loss of one direction of the loop (docs/architecture.md, Latency
// injection). Pure, seeded and reproducible: the same config and seed give the same sequence of
// decisions on every platform (the generator is std::mt19937_64, whose output the standard fixes;
// the uniform, normal and Pareto draws are computed here, not by the implementation-defined
// <random> distributions).
//
// Per sample: loss is decided first (its own generator), then the delay (another generator), so
// that changing the jitter does not change which samples are lost. The delay of a sample is
//     d = clamp(fixed_delay + J, 0, kMaxDelayMs)
// with the jitter J of the configured distribution:
//   uniform  J ~ U[0, width]
//   normal   J ~ N(0, stddev^2)                      (d clamped at 0)
//   spikes   J = 0 with probability 1 - p, else a Pareto(x_min = min, alpha) spike truncated to
//            [min, max] (heavy-tailed: P(J > x) ~ x^-alpha between min and max)
// Loss: independent (each sample lost with probability p) or Gilbert-Elliott (two states, Good
// and Bad; a sample is lost with probability loss_good or loss_bad of the current state, then the
// state moves G -> B with probability p_good_to_bad, B -> G with p_bad_to_good).
//
// Ordering: kReleaseTime releases each sample at arrival + d, so a sample may overtake an
// earlier one whose delay was longer (reordering, as on a network with many paths); kFifo
// releases it at max(arrival + d, release time of the previous sample kept), so the order of
// arrival is kept and a long delay also holds back the samples behind it (head-of-line blocking,
// as on one TCP-like stream).

#include <cstdint>
#include <random>
#include <string>

namespace quad::impair {

/// Largest delay ever drawn [ms]; longer draws are clamped to it.
inline constexpr double kMaxDelayMs = 60000.0;

enum class JitterKind { kNone, kUniform, kNormal, kSpikes };

struct JitterConfig {
  JitterKind kind = JitterKind::kNone;
  double uniform_width_ms = 0.0;   ///< kUniform: J ~ U[0, width] [ms], >= 0
  double normal_stddev_ms = 0.0;   ///< kNormal: standard deviation [ms], >= 0
  double spike_probability = 0.0;  ///< kSpikes: probability of a spike, in [0, 1]
  double spike_min_ms = 0.0;       ///< kSpikes: smallest spike [ms], > 0
  double spike_max_ms = 0.0;       ///< kSpikes: largest spike [ms], >= spike_min_ms
  double spike_alpha = 1.5;        ///< kSpikes: Pareto tail index, > 0
};

enum class LossKind { kNone, kIndependent, kGilbertElliott };

struct LossConfig {
  LossKind kind = LossKind::kNone;
  double probability = 0.0;    ///< kIndependent: loss probability, in [0, 1]
  double p_good_to_bad = 0.0;  ///< kGilbertElliott: P(G -> B) per sample, in [0, 1]
  double p_bad_to_good = 1.0;  ///< kGilbertElliott: P(B -> G) per sample, in (0, 1]
  double loss_good = 0.0;      ///< kGilbertElliott: loss probability in G, in [0, 1]
  double loss_bad = 1.0;       ///< kGilbertElliott: loss probability in B, in [0, 1]
};

enum class Ordering { kReleaseTime, kFifo };

/// One direction's impairment. Ranges as in common/config/system.proto (LinkImpairment).
struct ImpairmentConfig {
  double fixed_delay_ms = 0.0;  ///< [ms], in [0, 10000]
  JitterConfig jitter;
  LossConfig loss;
  Ordering ordering = Ordering::kReleaseTime;
  uint32_t max_queue = 4096;  ///< samples held at most by the delay line, >= 1
};

/// "" if c is within the ranges above, else the first violation ("jitter.spike_max_ms < ...").
std::string checkImpairment(const ImpairmentConfig& c);

/// Stationary probability of the Bad state, p_good_to_bad / (p_good_to_bad + p_bad_to_good).
double gilbertElliottBadProbability(const LossConfig& c);
/// Long-run loss rate of the Gilbert-Elliott chain: pi_G loss_good + pi_B loss_bad.
double gilbertElliottLossRate(const LossConfig& c);

/// The delay distribution's quantile, q in [0, 1] [ms] (fixed delay + jitter, clamped), for
/// tests and docs: the draws' sample quantiles converge to it.
double delayQuantileMs(const ImpairmentConfig& c, double q);

/// What happens to one sample.
struct Decision {
  bool lost = false;
  int64_t release_ns = 0;      ///< when it is to be delivered (not lost) [ns, the arrival clock]
  int64_t drawn_delay_ns = 0;  ///< the delay drawn for it (before FIFO hold-back) [ns]
};

class Impairment {
 public:
  /// `seed` and `stream` pick the generators (two directions of one seed use streams 0 and 1).
  /// @throws std::invalid_argument with checkImpairment's message if c is out of range.
  Impairment(const ImpairmentConfig& c, uint64_t seed, uint64_t stream);

  /// The fate of the next sample, arrived at arrival_ns (non-decreasing from call to call).
  Decision next(int64_t arrival_ns);

  /// The next loss decision alone (advances only the loss generator and chain).
  bool drawLoss();
  /// The next delay alone [ms] (advances only the delay generator).
  double drawDelayMs();

  const ImpairmentConfig& config() const { return config_; }

 private:
  double uniform01(std::mt19937_64& g);  // [0, 1), 53 bits
  double standardNormal();               // Box-Muller, caches the second value

  ImpairmentConfig config_;
  std::mt19937_64 loss_rng_;
  std::mt19937_64 delay_rng_;
  bool bad_ = false;  // Gilbert-Elliott state, starts Good
  bool have_spare_normal_ = false;
  double spare_normal_ = 0.0;
  bool have_last_release_ = false;
  int64_t last_release_ns_ = 0;
};

}  // namespace quad::impair
