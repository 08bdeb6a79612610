#pragma once

// The pure logic of a latency campaign (quadlab): expanding a validated campaign into its cases,
// judging each case's figures against its group's pass criteria, and formatting the results as
// a table, CSV and JUnit XML. No middleware, no files: services/lab/quadlab_main.cc does the
// flying (offline here, over DDS in services/lab/realtime) and the writing.
// Design, the criteria and the outputs: docs/latency_lab.md.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/config/campaign_config.h"
#include "common/control/controller.h"
#include "common/sim/closed_loop.h"

namespace quad::lab {

/// One case: a combination of its group's sweep values.
struct CaseSpec {
  int group = 0;     ///< index into CampaignConfig::groups
  long index = 0;    ///< 0-based position among all the campaign's cases
  std::string name;  ///< "law=... weights=... delay=... jitter=... loss=... rep=..."
  control::ControllerKind law = control::ControllerKind::kClassic;
  config::NamedWeights weights;
  long delay_periods = 0;  ///< [periods]
  double delay_ms = 0.0;   ///< delay_periods / rate_hz [ms]
  config::JitterValue jitter;
  config::LossValue loss;
  uint32_t repetition = 0;  ///< 0-based
  uint64_t seed = 0;        ///< injection seed, campaign seed + repetition
};

/// Every case of the campaign, group by group; within a group ordered by weight set, law, delay,
/// jitter, loss, repetition (the order of the spec's lists). campaign.total_cases entries.
std::vector<CaseSpec> expandCases(const config::CampaignConfig& campaign);

/// Why a run ended before its scenario's duration.
enum class Stop {
  kNone,             ///< flew the whole duration
  kLeftEnvelope,     ///< a state left the plant's envelope (not finite or beyond a bound)
  kControllerError,  ///< the controller threw
  kRuntimeError,     ///< the real-time run failed (a process exited badly)
};
/// "none", "left_envelope", "controller_error", "runtime_error".
const char* toString(Stop stop);

/// What a case's run measured.
struct CaseOutcome {
  Stop stop = Stop::kNone;
  std::string stop_detail;  ///< the message behind a stop (empty for kNone)
  /// The deterministic convergence verdict (sim/delay_margin.h): inside the envelope and ||x_I||
  /// peaks lower over the last quarter than over the third. False for a stopped run.
  bool converging = false;
  double cost = 0.0;  ///< J of eq. (19), attitude part, over the rows flown
  /// max over the rows flown of ||x_I - x_I,ref||_inf against the same law's undelayed offline
  /// run [rad, rad/s].
  double max_attitude_deviation = 0.0;
  double final_attitude_norm = 0.0;           ///< ||x_I|| of the last row flown
  long failsafe_entries = 0;                  ///< plant failsafe entries (0 offline)
  std::optional<double> loop_latency_p99_ms;  ///< plant loop latency p99 [ms] (real time only)
  double wall_time_s = 0.0;                   ///< wall time of the case [s]
};

/// One criterion's result; `checked` false when the group does not set it.
struct CriterionResult {
  bool checked = false;
  bool pass = true;
  std::string violation;  ///< e.g. "max_attitude_deviation: 0.52 > 0.1" (empty when it passes)
};

enum class Verdict {
  kPass,
  kFail,             ///< a must-pass case with a violated criterion
  kFailInformative,  ///< an informative case with a violated criterion (the campaign passes)
  kError,            ///< the run itself failed (Stop::kRuntimeError): no figures to judge
};
/// "PASS", "FAIL", "FAIL-INFO", "ERROR".
const char* toString(Verdict v);

/// The four criteria of campaign.proto's PassCriteria, in its order.
struct CaseJudgement {
  CriterionResult deviation, final_norm, failsafe, latency;
  Verdict verdict = Verdict::kPass;
  /// The violations joined by "; " (empty when every criterion holds).
  std::string violations() const;
};

/// Judges an outcome. A stopped run (outcome.stop != kNone) violates the deviation and final
/// norm criteria whatever its figures; a REALTIME outcome without a latency figure violates
/// max_loop_latency_p99_ms. A run that failed (Stop::kRuntimeError) is Verdict::kError in
/// every group.
CaseJudgement judge(const config::PassCriteria& criteria, bool must_pass,
                    const CaseOutcome& outcome);

/// A case with its result, plus the theoretical delay margin of its law and weight set
/// (control/delay_margin.h: the least attitude-channel margin [periods]; +inf without a
/// crossover).
struct CaseResult {
  CaseSpec spec;
  CaseOutcome outcome;
  CaseJudgement judgement;
  double theory_margin_periods = 0.0;
};

/// max over the first min(a, b) rows of ||x_I^a - x_I^b||_inf (rows from t = 0, same step).
/// 0 when either is empty.
double attitudeDeviation(const sim::Trajectory& a, const sim::Trajectory& b);

/// A number as the outputs print it: %.6g, "inf"/"-inf"/"nan" spelled out.
std::string formatFigure(double v);

/// The header line and one line per case of DIR/cases.csv (columns: docs/latency_lab.md).
std::string casesCsv(const config::CampaignConfig& campaign,
                     const std::vector<CaseResult>& results);

/// The results table: one row per case, the same figures as the CSV (same formatting), then a
/// summary line "N cases: P passed, F failed (must pass), I failed (informative)" (and ", E
/// errors" when a run failed).
std::string resultsTable(const config::CampaignConfig& campaign,
                         const std::vector<CaseResult>& results);

/// Escapes &, <, >, " and ' for XML text and attribute values, and replaces characters XML 1.0
/// does not allow (control characters other than tab, newline and carriage return) by '?'.
std::string xmlEscape(const std::string& text);

/// The JUnit XML report: <testsuites> named after the campaign, one <testsuite> per group, one
/// <testcase> per case. A failing must-pass case holds <failure message="violations">; a failing
/// informative case holds <skipped message="informative case failed: violations"> (CI shows it,
/// the build does not fail); a case whose run failed holds <error message="reason">; every
/// case's figures are in its <system-out>.
std::string junitXml(const config::CampaignConfig& campaign,
                     const std::vector<CaseResult>& results);

/// Counts of a result set.
struct Tally {
  long passed = 0, failed = 0, failed_informative = 0, errors = 0;
};
Tally tally(const std::vector<CaseResult>& results);

/// One row of the delay-margin table.
struct MarginRow {
  control::ControllerKind law = control::ControllerKind::kClassic;
  std::string weights;
  // Theory (control/delay_margin.h), the attitude channel with the least margin.
  double theory_periods = 0.0;        ///< tau / T [periods] (+inf: no crossover)
  double theory_ms = 0.0;             ///< tau [ms]
  long theory_critical_periods = -1;  ///< d_th, smallest whole delay above tau / T (-1: none)
  double crossover_rad_s = 0.0;       ///< w_c [rad/s]
  double phase_margin_deg = 0.0;      ///< PM [deg]
  // Deterministic bisection (sim/delay_margin.h).
  bool undelayed_converges = false;
  bool found = false;        ///< a diverging delay was found up to max_delay_periods
  long first_diverging = 0;  ///< d_meas [periods]
  int runs = 0;              ///< runs the bisection flew
  double wall_time_s = 0.0;  ///< its wall time [s]
  // Real-time bisection over DDS (services/lab/realtime/realtime_margin.h), when measured.
  bool realtime_measured = false;
  bool realtime_undelayed_converges = false;
  bool realtime_found = false;               ///< a diverging delay up to the maximum was found
  double realtime_first_diverging_ms = 0.0;  ///< [ms]
  double realtime_first_diverging_periods = 0.0;
  /// The whole-period delay the first diverging run flew with (its median seq - answered_seq).
  double realtime_first_diverging_lag_periods = 0.0;
  int realtime_runs = 0;
  double realtime_wall_time_s = 0.0;  ///< [s]
};

/// "d_meas" as printed: the number, "none" (d = 0 does not converge) or "> max".
std::string measuredText(const MarginRow& row, long max_delay_periods);

/// The real-time margin as printed: the delay in periods, "none", "> max" or "-" (not
/// measured).
std::string realtimeText(const MarginRow& row, double realtime_max_delay_ms, double rate_hz);

/// DIR/margins.csv: header and one line per row (the realtime_* fields empty when not
/// measured).
std::string marginsCsv(const std::vector<MarginRow>& rows, double rate_hz);

/// The margin table as printed; the real-time columns when any row has them.
std::string marginsTable(const std::vector<MarginRow>& rows, long max_delay_periods,
                         double realtime_max_delay_ms, double rate_hz);

}  // namespace quad::lab
