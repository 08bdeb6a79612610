#include "services/lab/realtime/realtime_margin.h"

#include <google/protobuf/text_format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "common/sim/delay_margin.h"

namespace quad::lab {

namespace {

constexpr double kMaxDelayMs = 10000.0;  // system.proto: injection delay_ms bound [ms]
constexpr long kMaxAge = 10000;          // system.proto: plant.max_control_age_periods bound
constexpr long kAgeSlackPeriods = 20;    // beyond the largest delay: loop latency, host stalls
constexpr long kFailsafeSlackPeriods = 50;

std::string delayDirName(double delay_ms) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "delay_%.4gms", delay_ms);
  return buf;
}

}  // namespace

std::string delayedConfigText(const std::string& base_text, double delay_ms, long max_age) {
  config::pb::SystemConfig msg =
      config::parseSystemConfigText(base_text, "RealtimeMarginSpec.base.system_config_text");
  msg.mutable_injection()->mutable_control_to_plant()->set_delay_ms(delay_ms);
  msg.mutable_plant()->set_max_control_age_periods(static_cast<uint32_t>(max_age));
  const auto failsafe = static_cast<uint32_t>(max_age + kFailsafeSlackPeriods);
  if (msg.plant().failsafe_after_periods() < failsafe) {
    msg.mutable_plant()->set_failsafe_after_periods(failsafe);
  }
  std::string text;
  if (!google::protobuf::TextFormat::PrintToString(msg, &text)) {
    throw std::runtime_error("delayedConfigText: cannot print the config");
  }
  return text;
}

RealtimeMarginRun classifyRealtimeRun(const RealtimeRunResult& run, double delay_ms) {
  RealtimeMarginRun m;
  m.delay_ms = delay_ms;
  m.plant_exit = run.plant_exit;
  m.failsafe_entries = run.failsafe_entries;
  m.overruns = run.overruns;
  m.answer_lag_p50_periods = run.answer_lag_p50_periods;
  m.loop_latency_p50_ms = run.loop_latency_p50_ms;
  m.final_attitude_norm = run.final_attitude_norm;
  m.wall_time_s = run.wall_time_s;
  if (run.terminal || run.trajectory.x.size() < 9) return m;  // not converging
  const sim::Convergence c = sim::classifyConvergence(run.trajectory);
  m.peak_third_quarter = c.peak_third_quarter;
  m.peak_last_quarter = c.peak_last_quarter;
  m.converging = run.plant_exit == 0 && run.failsafe_entries == 0 && c.converging;
  return m;
}

RealtimeMargin measureRealtimeDelayMargin(const RealtimeMarginSpec& spec) {
  if (!(spec.max_delay_ms > 0.0) || spec.max_delay_ms > kMaxDelayMs) {
    throw std::invalid_argument("measureRealtimeDelayMargin: max_delay_ms = " +
                                std::to_string(spec.max_delay_ms) + ": must be in (0, 10000] [ms]");
  }
  if (!(spec.resolution_ms >= 0.0) || !std::isfinite(spec.resolution_ms)) {
    throw std::invalid_argument("measureRealtimeDelayMargin: resolution_ms = " +
                                std::to_string(spec.resolution_ms) + ": must be finite and >= 0");
  }
  if (spec.max_control_age_periods < 0 || spec.max_control_age_periods > kMaxAge) {
    throw std::invalid_argument("measureRealtimeDelayMargin: max_control_age_periods = " +
                                std::to_string(spec.max_control_age_periods) +
                                ": must be in [0, 10000]");
  }
  if (!(spec.max_overrun_fraction >= 0.0 && spec.max_overrun_fraction <= 1.0)) {
    throw std::invalid_argument("measureRealtimeDelayMargin: max_overrun_fraction = " +
                                std::to_string(spec.max_overrun_fraction) + ": must be in [0, 1]");
  }
  if (spec.overrun_retries < 0 || spec.overrun_retries > 10) {
    throw std::invalid_argument("measureRealtimeDelayMargin: overrun_retries = " +
                                std::to_string(spec.overrun_retries) + ": must be in [0, 10]");
  }
  const config::SystemConfig cfg = config::parseSystemConfig(
      spec.base.system_config_text, "RealtimeMarginSpec.base.system_config_text");
  RealtimeMargin m;
  m.rate_hz = cfg.loop.rate_hz;
  const double period_ms = 1000.0 / cfg.loop.rate_hz;
  const double resolution = spec.resolution_ms > 0.0 ? spec.resolution_ms : period_ms;
  long max_age = spec.max_control_age_periods;
  if (max_age == 0) {
    max_age = std::min(
        kMaxAge, static_cast<long>(std::ceil(spec.max_delay_ms / period_ms)) + kAgeSlackPeriods);
  }
  const auto converges = [&](double delay_ms) {
    RealtimeRunSpec run = spec.base;
    run.system_config_text = delayedConfigText(spec.base.system_config_text, delay_ms, max_age);
    run.work_dir = spec.base.work_dir + "/" + delayDirName(delay_ms);
    RealtimeMarginRun r;
    for (int flight = 0; flight <= spec.overrun_retries; ++flight) {
      const RealtimeRunResult result = runRealtime(run);
      ++m.flights;
      r = classifyRealtimeRun(result, delay_ms);
      r.flights = flight + 1;
      if (static_cast<double>(result.overruns) <=
          spec.max_overrun_fraction * static_cast<double>(result.cycles)) {
        break;
      }
    }
    m.flown.push_back(r);
    ++m.runs;
    return r.converging;
  };
  const auto toPeriods = [&](double ms) { return ms < 0.0 ? -1.0 : ms / period_ms; };

  m.undelayed_converges = converges(0.0);
  if (!m.undelayed_converges) {
    m.first_diverging_ms = 0.0;
    m.first_diverging_periods = 0.0;
    m.first_diverging_lag_periods = m.flown.back().answer_lag_p50_periods;
    return m;
  }
  double lo = 0.0;  // converges
  double hi = std::min(period_ms, spec.max_delay_ms);
  while (true) {
    if (!converges(hi)) break;
    lo = hi;
    if (hi >= spec.max_delay_ms) {
      m.first_diverging_ms = std::numeric_limits<double>::infinity();
      m.first_diverging_periods = std::numeric_limits<double>::infinity();
      m.last_converging_ms = lo;
      m.last_converging_periods = toPeriods(lo);
      return m;
    }
    hi = std::min(2.0 * hi, spec.max_delay_ms);
  }
  double hi_lag = m.flown.back().answer_lag_p50_periods;
  while (hi - lo > resolution * (1.0 + 1e-9)) {  // lo converges, hi does not
    const double mid = lo + 0.5 * (hi - lo);
    if (converges(mid)) {
      lo = mid;
    } else {
      hi = mid;
      hi_lag = m.flown.back().answer_lag_p50_periods;
    }
  }
  m.found = true;
  m.first_diverging_ms = hi;
  m.last_converging_ms = lo;
  m.first_diverging_periods = toPeriods(hi);
  m.last_converging_periods = toPeriods(lo);
  m.first_diverging_lag_periods = hi_lag;
  return m;
}

}  // namespace quad::lab
