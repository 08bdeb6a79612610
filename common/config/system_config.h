#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/config/config_error.h"
#include "common/config/system.pb.h"
#include "common/control/controller.h"
#include "common/control/weights.h"
#include "common/impair/impairment.h"
#include "common/model/quadrotor_params.h"
#include "common/model/state_envelope.h"

namespace quad::config {

// Typed, validated form of common/config/system.proto (message quad.config.pb.SystemConfig): the
// configuration shared by the plant, controller and monitor services. Every value is finite and
// within the ranges documented in system.proto; periods given there in [ms] are converted to [s]
// here. Obtain instances from parseSystemConfig / loadSystemConfig / defaultSystemConfig: the
// structs have no default member values of their own (system.proto holds the defaults).

/// Timing shared by all services.
struct LoopTimingConfig {
  double rate_hz;           ///< plant loop rate [Hz], in [1, 10000]
  double dt_s;              ///< plant integration step [s], 1 / rate_hz
  double deadline_periods;  ///< DDS DEADLINE of the state and control topics [loop periods]
  double deadline_s;        ///< the same in [s], deadline_periods / rate_hz
};

enum class PlantMode {
  kRealtime,  ///< steps on the steady clock at rate_hz, zero-order hold of the latest control
  kLockstep,  ///< publishes state n and waits for the control answering n before stepping
};

struct PlantConfig {
  PlantMode mode;
  double duration_s;  ///< simulated time to fly [s], in [0, 86400]; 0 = until a signal
  long steps;         ///< duration_s * rate_hz, a whole number; 0 = unbounded
  /// Initial state [x xdot y ydot z zdot phi phidot theta thetadot psi psidot]
  /// ([m], [m/s], [rad], [rad/s]); eq. (82) unless configured.
  Eigen::Matrix<double, 12, 1> x0;
  unsigned failsafe_after_periods;  ///< real-time: periods without valid control, in [1, 1e5]
  double start_timeout_s;           ///< wait for the first control [s], in (0, 3600]
  double lockstep_timeout_s;        ///< lockstep: give up after this long unanswered [s]
  double lockstep_resend_s;         ///< lockstep: resend the state after this long [s]
  bool lockstep_paced;              ///< lockstep: never step faster than rate_hz
  /// Lockstep: apply the control answering state n - d (n < d: state 0's) [periods], in
  /// [0, 10000]; 0 in real-time mode.
  long lockstep_delay_periods;
  /// Real time: a late control answering a state at most this many periods old, and newer than
  /// the held one, is applied (0 = on-time controls only) [periods], in [0, 10000]; 0 in
  /// lockstep.
  long max_control_age_periods;
  double report_period_s;           ///< PlantReport period [s]
  int loop_thread_priority;         ///< real-time loop thread SCHED_FIFO priority, 0 = normal
  /// CPUs every thread of the plant runs on, ascending, distinct, each in [0, kMaxCpuId];
  /// empty: every CPU available to it.
  std::vector<int> cpu_affinity;
  /// Bounds on every state the plant publishes (x0 inside them); see StateEnvelope.
  quad::model::StateEnvelope state_envelope;
};

struct ControllerConfig {
  quad::control::ControllerKind initial;  ///< law running at start-up
  quad::control::SdreWeights weights;     ///< Q = diag(q_diag), R = diag(r_diag)
  std::array<double, 6> q_diag;           ///< diagonal of Q (a single configured q repeated)
  std::array<double, 3> r_diag;           ///< diagonal of R (a single configured r repeated)
  quad::control::AltitudeConfig altitude;
  double status_period_s;       ///< ControllerStatus heartbeat period [s]
  int control_thread_priority;  ///< control-path thread SCHED_FIFO priority, 0 = normal
  /// CPUs every thread of the controller runs on, as PlantConfig::cpu_affinity.
  std::vector<int> cpu_affinity;
  double max_swap_requests_per_s;  ///< swap requests considered per second, in [0.01, 1000]
  uint32_t swap_request_burst;     ///< swap requests considered at once, in [1, 1000]
  uint32_t ownership_strength;     ///< control writer OWNERSHIP_STRENGTH, in [1, 1000000]
  /// Instance name for reports; empty: the service chooses "<host>-<pid>" (defaultInstanceName).
  std::string instance_name;
  /// Tests only: shift of the control path's timestamps (controller.test_clock_shift_ms) [ns].
  int64_t test_clock_shift_ns = 0;
};

/// Bounds of controller.ownership_strength, and its default (a primary).
inline constexpr uint32_t kMaxOwnershipStrength = 1000000;
inline constexpr uint32_t kDefaultOwnershipStrength = 100;
/// Largest CPU id of plant.cpu_affinity and controller.cpu_affinity (CPU_SETSIZE - 1).
inline constexpr int kMaxCpuId = 1023;
/// Bound of controller.instance_name.
inline constexpr std::size_t kMaxInstanceNameLength = 48;

/// Empty if `name` is a valid instance name (1 to kMaxInstanceNameLength characters of
/// [A-Za-z0-9._-]), else what is wrong with it.
std::string instanceNameError(const std::string& name);
/// "<host>-<pid>", cut to kMaxInstanceNameLength, characters outside [A-Za-z0-9._-] as '_'.
std::string defaultInstanceName();

struct MonitorConfig {
  double window_s;           ///< statistics window [s], in [0.1, 3600]
  uint32_t every_nth_cycle;  ///< the monitor receives the loop topics of every N-th cycle, >= 1
  double flush_period_s;     ///< run-log flush period [s]
  double transient_s;        ///< transient measured after each controller switch [s], in (0, 60]
  uint32_t max_vehicles;     ///< vehicles tracked at most, in [1, 64]; further ids are dropped
};

/// Admission of discovered participants (system.proto DiscoverySection).
struct DiscoveryConfig {
  double new_participants_per_s;   ///< tokens gained a second, in [0.1, 10000]
  uint32_t new_participant_burst;  ///< tokens at most and at start, in [1, 1000]
  double rate_limited_hold_s;      ///< [s] a refused participant stays ignored, in [0.5, 3600]
};

/// Injected latency, jitter and loss (system.proto LatencyInjection): a direction without a value
/// has no injection stage.
struct InjectionConfig {
  uint64_t seed;
  std::optional<impair::ImpairmentConfig> state_to_controller;  ///< applied by the controller
  std::optional<impair::ImpairmentConfig> control_to_plant;     ///< applied by the plant
};

/// Stream of InjectionConfig::seed used by each direction (impair::Impairment's `stream`).
inline constexpr uint64_t kStateToControllerStream = 0;
inline constexpr uint64_t kControlToPlantStream = 1;

struct SystemConfig {
  uint32_t vehicle_id;  ///< key of every topic, in [0, 2^31)
  quad::model::QuadrotorParams params;
  quad::model::ActuatorModel actuator;  ///< actuator model of the plant
  LoopTimingConfig loop;
  PlantConfig plant;
  ControllerConfig controller;
  MonitorConfig monitor;
  InjectionConfig injection;
  DiscoveryConfig discovery;
};

/// Parses protobuf text format into the schema message, without range checks (a caller may
/// change fields, e.g. from command-line flags, before the one validation). Throws ConfigError
/// "<source>:<line>:<col>: <message>" for syntax errors and unknown fields.
pb::SystemConfig parseSystemConfigText(const std::string& text, const std::string& source_name);

/// Validates the schema message and converts it to the typed form. Throws ConfigError, one line
/// per violated field: "<source>: <field path> = <value>: must be <allowed range>".
SystemConfig validateSystemConfig(const pb::SystemConfig& msg, const std::string& source_name);

/// The text of the config file at path. Throws ConfigError "<path>: cannot read ...".
std::string readSystemConfigFile(const std::string& path);

/// parseSystemConfigText, then validateSystemConfig.
/// source_name is only used to prefix error messages. Throws ConfigError, one line per problem:
/// "<source>:<line>:<col>: <message>" for syntax errors and unknown fields,
/// "<source>: <field path> = <value>: must be <allowed range>" for validation errors.
SystemConfig parseSystemConfig(const std::string& text, const std::string& source_name);

/// Reads the file at path and calls parseSystemConfig(text, path). Throws ConfigError,
/// including when the file cannot be read.
SystemConfig loadSystemConfig(const std::string& path);

/// Every default of system.proto (parseSystemConfig of an empty text).
SystemConfig defaultSystemConfig();

/// "" if q and r are acceptable attitude weights, else one message per offending entry, joined by
/// "; ", naming the entry and its allowed range (e.g. "q_diag[2] = 0: the weight on theta
/// (entries 0, 2, 4 weigh the angles) must be > 0, ..."). The rules are those of the config files:
/// every entry finite, q >= 0 with the angle entries 0, 2, 4 > 0, r > 0. Meant for weight-swap
/// requests received at run time.
std::string validateWeightDiagonals(const std::array<double, 6>& q, const std::array<double, 3>& r);

/// Q = diag(q), R = diag(r).
/// @throws std::invalid_argument with the validateWeightDiagonals message if it is not empty.
quad::control::SdreWeights weightsFromDiagonals(const std::array<double, 6>& q,
                                                const std::array<double, 3>& r);

}  // namespace quad::config
