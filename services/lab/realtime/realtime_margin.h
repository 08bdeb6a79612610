#pragma once

// The real-time delay margin: the smallest fixed delay on the controls (injection
// control_to_plant.delay_ms) at which the loop flown in real time over DDS (runRealtime) stops
// converging, found by bisection. The plant applies late controls (plant.max_control_age_periods)
// so that a delay of several periods is flown as a zero-order hold of the newest answer instead
// of ending in the failsafe. The deterministic counterpart (whole periods, offline or lockstep):
// common/sim/delay_margin.h; theory: common/control/delay_margin.h; the three side by side:
// docs/model_and_control.md, "Delay margin".
//
// Converging: the plant completed its run (exit 0; exit 3, the terminal safe state, is not
// converging), never entered the failsafe (its hover input is not the law under test), and
// sim::classifyConvergence holds on the trajectory (||x_I|| peaks lower over the last quarter
// than over the third). The effective delay of a run is the measured round trip rounded up to
// whole periods (answer_lag_p50_periods), so the verdict changes in steps of about one period of
// delay_ms.

#include <string>
#include <vector>

#include "services/lab/realtime/realtime_run.h"

namespace quad::lab {

struct RealtimeMarginSpec {
  /// The case: its config (law, weights, rate, duration, x0, other injection fields kept) and
  /// where to run. Each run's files go to base.work_dir/delay_<ms>ms/.
  RealtimeRunSpec base;
  double max_delay_ms = 100.0;  ///< largest delay tried [ms], in (0, 10000]
  /// The bisection stops when the bracket is this narrow [ms], > 0; 0 = one loop period.
  double resolution_ms = 0.0;
  /// plant.max_control_age_periods of every run: 0 = ceil(max_delay_ms / period) + 20, enough
  /// for every delay tried plus the loop's own latency and host stalls; else in [1, 10000].
  /// plant.failsafe_after_periods is raised to at least this + 50 (the first late answer comes
  /// only after the delay).
  long max_control_age_periods = 0;
  /// A run whose plant overran (woke more than a period late) in more than this fraction of its
  /// cycles did not hold the loop rate, so its delay in periods is not delay_ms / T: it is flown
  /// again, at most overrun_retries times (the last flight counts). In [0, 1].
  double max_overrun_fraction = 0.01;
  int overrun_retries = 2;  ///< in [0, 10]
};

/// One run of the bisection.
struct RealtimeMarginRun {
  double delay_ms = 0.0;  ///< injected control_to_plant.delay_ms [ms]
  bool converging = false;
  int plant_exit = -1;
  uint64_t failsafe_entries = 0;
  uint64_t overruns = 0;
  int flights = 1;                      ///< 1 + the retries after too many overruns
  double answer_lag_p50_periods = 0.0;  ///< the delay the inputs flew with [periods]
  double loop_latency_p50_ms = 0.0;
  double final_attitude_norm = 0.0;
  double peak_third_quarter = 0.0, peak_last_quarter = 0.0;  ///< classifyConvergence's figures
  double wall_time_s = 0.0;
};

struct RealtimeMargin {
  bool undelayed_converges = false;  ///< delay 0 converges (the bisection needs it)
  /// A diverging delay in (0, max_delay_ms] was found.
  bool found = false;
  /// The smallest diverging delay found [ms] (0 if delay 0 does not converge; +inf if none up to
  /// max_delay_ms) and the largest converging one below it [ms] (-1 if none).
  double first_diverging_ms = 0.0, last_converging_ms = -1.0;
  /// The same in loop periods (delay_ms * rate_hz / 1000) [periods].
  double first_diverging_periods = 0.0, last_converging_periods = -1.0;
  /// answer_lag_p50_periods of the first diverging run: the whole-period delay it flew with.
  double first_diverging_lag_periods = 0.0;
  double rate_hz = 0.0;
  int runs = 0;                          ///< delays tried
  int flights = 0;                       ///< runs flown, retries included
  std::vector<RealtimeMarginRun> flown;  ///< one per delay tried, in order
};

/// Whether a real-time run converges (file comment) and its classifyConvergence figures.
RealtimeMarginRun classifyRealtimeRun(const RealtimeRunResult& run, double delay_ms);

/// Bisection on the delay: delay 0 must converge; the upper end doubles from one loop period
/// until a run does not converge (or reaches max_delay_ms), then the bracket halves down to
/// resolution_ms. Assumes the verdict is monotone in the delay (not checked between the runs).
/// Runs one real-time case after the other on base.domain_id.
/// @throws std::invalid_argument for a bad spec (ranges above; the config as runRealtime);
///         whatever runRealtime throws for a run that fails.
RealtimeMargin measureRealtimeDelayMargin(const RealtimeMarginSpec& spec);

/// base_text with injection.control_to_plant.delay_ms = delay_ms, plant.max_control_age_periods
/// = max_age and plant.failsafe_after_periods raised to at least max_age + 50; other fields as
/// given. @throws config::ConfigError for a text that does not parse.
std::string delayedConfigText(const std::string& base_text, double delay_ms, long max_age);

}  // namespace quad::lab
