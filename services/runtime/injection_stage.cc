#include "services/runtime/injection_stage.h"

#include <spdlog/spdlog.h>

#include "services/runtime/realtime.h"

namespace quad::services {
namespace {

double ms(int64_t ns) {
  return static_cast<double>(ns) * 1e-6;
}

std::string number(double v) {
  return fmt::format("{:g}", v);
}

}  // namespace

std::string describeInjection(const impair::ImpairmentConfig& c) {
  std::string s = "delay " + number(c.fixed_delay_ms) + " ms";
  const impair::JitterConfig& j = c.jitter;
  switch (j.kind) {
    case impair::JitterKind::kNone: break;
    case impair::JitterKind::kUniform:
      s += " + uniform [0, " + number(j.uniform_width_ms) + "] ms";
      break;
    case impair::JitterKind::kNormal:
      s += " + normal (stddev " + number(j.normal_stddev_ms) + " ms)";
      break;
    case impair::JitterKind::kSpikes:
      s += " + spikes (p " + number(j.spike_probability) + ", pareto [" + number(j.spike_min_ms) +
           ", " + number(j.spike_max_ms) + "] ms, alpha " + number(j.spike_alpha) + ")";
      break;
  }
  const impair::LossConfig& l = c.loss;
  switch (l.kind) {
    case impair::LossKind::kNone: s += "; loss none"; break;
    case impair::LossKind::kIndependent:
      s += "; loss independent p " + number(l.probability);
      break;
    case impair::LossKind::kGilbertElliott:
      s += "; loss gilbert_elliott (g->b " + number(l.p_good_to_bad) + ", b->g " +
           number(l.p_bad_to_good) + ", loss g " + number(l.loss_good) + ", b " +
           number(l.loss_bad) + "; rate " + number(impair::gilbertElliottLossRate(l)) + ")";
      break;
  }
  s += c.ordering == impair::Ordering::kFifo ? "; order fifo" : "; order release_time";
  s += "; max_queue " + std::to_string(c.max_queue);
  return s;
}

void addInjectionSummary(const std::string& direction, const impair::ImpairmentConfig& c,
                         const InjectionReport& r, KeyValueSummary* out) {
  const double rate =
      r.samples > 0 ? static_cast<double>(r.losses) / static_cast<double>(r.samples) : 0.0;
  out->text("injected_direction", direction)
      .text("injected_configured", describeInjection(c))
      .fixed("injected_configured_delay_p50_ms", impair::delayQuantileMs(c, 0.50), 3)
      .fixed("injected_configured_delay_p90_ms", impair::delayQuantileMs(c, 0.90), 3)
      .fixed("injected_configured_delay_p99_ms", impair::delayQuantileMs(c, 0.99), 3)
      .count("injected_samples", r.samples)
      .count("injected_losses", r.losses)
      .fixed("injected_loss_rate", rate, 4)
      .count("injected_overflows", r.overflows)
      .count("injected_reordered", r.reordered)
      .count("injected_pending", r.pending)
      .fixed("injected_delay_p50_ms", ms(r.delay.p50), 3)
      .fixed("injected_delay_p90_ms", ms(r.delay.p90), 3)
      .fixed("injected_delay_p99_ms", ms(r.delay.p99), 3)
      .fixed("injected_delay_max_ms", ms(r.delay.max), 3)
      .fixed("injected_delay_mean_ms", r.delay.mean * 1e-6, 3)
      .fixed("injected_release_lateness_p99_ms", ms(r.lateness.p99), 3);
}

void prepareReleaseThread(const std::string& name) {
  if (const std::string error = setCurrentThreadTimerSlack(1); !error.empty()) {
    spdlog::warn("cannot set the {} release thread's timer slack to 1 ns: {}", name, error);
  }
}

}  // namespace quad::services
