#pragma once

// One real-time case over DDS for the latency lab (quadlab, sdre_realtime_margin): the
// controller and the plant as real processes on one DDS domain, the plant in real time with
// whatever injection the config sets, and the figures a campaign judges, parsed from the plant's
// and the controller's key=value summaries and the plant's trajectory CSV
// (docs/services.md: the keys and the CSV format). The delay-margin bisection over it:
// realtime_margin.h. Design: docs/architecture.md, Latency injection.

#include <cstdint>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>

#include "common/config/system_config.h"
#include "common/sim/closed_loop.h"

namespace quad::lab {

struct RealtimeRunSpec {
  /// A complete SystemConfig, protobuf text format: plant.mode PLANT_REALTIME (the default) and a
  /// bounded plant.duration_s > 0.
  std::string system_config_text;
  int domain_id = 0;     ///< DDS domain of the run, in [0, 232]
  std::string bin_dir;   ///< build/services: plant/quad_plant, controller/quad_controller
  std::string profiles;  ///< QoS profile XML (deploy/dds/quad_qos.xml), may be empty
  /// DDS-Security of both services: --keystore DIR when not empty, --insecure when insecure,
  /// else neither (the services then read $QUAD_DDS_KEYSTORE / $QUAD_DDS_INSECURE).
  std::string keystore;
  bool insecure = false;
  /// The run's files, created if missing: system.pb.txt, trajectory.csv, plant.out, plant.log,
  /// controller.out, controller.log.
  std::string work_dir;
  double timeout_s = 60;  ///< whole run, start-up included [s], > 0
  /// Polled every 20 ms while the plant flies (empty: never): true stops both processes and
  /// runRealtime throws RealtimeRunCancelled (e.g. the caller got SIGINT; the services run in
  /// process groups of their own, so a terminal's SIGINT does not reach them).
  std::function<bool()> cancelled;
};

/// runRealtime stopped because RealtimeRunSpec::cancelled said so.
class RealtimeRunCancelled : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RealtimeRunResult {
  int plant_exit = -1, controller_exit = -1;  ///< shell-style exit statuses
  std::map<std::string, std::string> plant_summary, controller_summary;  ///< key=value
  /// From the plant's trajectory CSV: t, x, u (commanded), answered (-1: none / failsafe) and
  /// u_applied = the config's actuator model applied to u (as the plant does). steps + 1 rows
  /// for a completed run; for a terminal one (exit 3) up to the last valid state, with
  /// left_envelope set. solve_time_s is empty (the controller's figures are in its summary).
  sim::Trajectory trajectory;
  bool terminal = false;  ///< plant exit 3: it stopped in its terminal safe state
  double rate_hz = 0.0;   ///< loop.rate_hz of the config
  uint64_t steps = 0;     ///< plant.duration_s * rate_hz
  uint64_t cycles = 0;
  uint64_t failsafe_entries = 0, failsafe_cycles = 0;
  uint64_t controls_on_time = 0, controls_applied_late = 0, controls_late = 0;
  uint64_t controls_missing = 0;
  uint64_t max_control_age_periods = 0;  ///< as the plant ran it
  /// Real-time cycles that woke more than a period late (the plant then restarts its schedule,
  /// so simulated time falls behind wall time and a delay in ms spans fewer periods).
  uint64_t overruns = 0;
  /// Plant loop latency (state published -> its control delivered, injected delays included)
  /// [ms].
  double loop_latency_p50_ms = 0, loop_latency_p99_ms = 0, loop_latency_max_ms = 0;
  /// control_to_plant injection: configured distribution and measured delay [ms]; 0 without a
  /// stage (injected false).
  bool injected = false;
  double injected_configured_p50_ms = 0, injected_configured_p99_ms = 0;
  double injected_measured_p50_ms = 0, injected_measured_p99_ms = 0;
  /// seq - answered_seq over the rows that answer a state [periods]: the delay each input flew
  /// with (nearest rank; 0 when no row answers one).
  double answer_lag_p50_periods = 0, answer_lag_max_periods = 0;
  double final_attitude_norm = 0;  ///< ||x7..x12|| of the last row
  double wall_time_s = 0;          ///< of the whole run [s]
};

/// Writes the config to work_dir/system.pb.txt, spawns quad_controller then quad_plant
/// (posix_spawn, each in its own process group; SIGTERM then SIGKILL on timeout or exception),
/// waits for the plant to end, stops the controller (SIGTERM, 10 s grace), parses both summaries
/// and the trajectory.
/// @throws config::ConfigError for a config that does not validate (the field named);
///         std::invalid_argument for a config in lockstep or with duration 0, or a bad spec
///         (empty bin_dir or work_dir, timeout_s <= 0, domain outside [0, 232]);
///         std::runtime_error naming what failed: a binary missing, a process that could not be
///         started, the plant not ending within timeout_s, a plant exit other than 0 or 3 or a
///         controller exit other than 0 (with the tail of its log), a summary key or the
///         trajectory missing or malformed; RealtimeRunCancelled (see cancelled).
RealtimeRunResult runRealtime(const RealtimeRunSpec& spec);

/// The key=value lines of a summary (other lines ignored; a repeated key keeps its last value).
std::map<std::string, std::string> parseSummary(const std::string& text);

/// Parses a plant trajectory CSV (header `seq,t,x1..x12,u1..u4,answered_seq,controller,failsafe`,
/// one row per state, seqs 0, 1, 2, ...) into t, x, u and answered; u_applied from `plant`'s
/// actuator. `source` names the file in errors.
/// @throws std::runtime_error naming the line for a wrong header, a row of the wrong width, a
///         field that is not a finite number, or a seq out of order.
sim::Trajectory parseTrajectoryCsv(const std::string& text, const model::Quadrotor& plant,
                                   const std::string& source);

}  // namespace quad::lab
