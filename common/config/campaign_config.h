#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/config/config_error.h"
#include "common/config/experiment_config.h"
#include "common/config/system_config.h"
#include "common/control/controller.h"
#include "common/impair/impairment.h"

namespace quad::config {

// Typed, validated form of common/config/campaign.proto (message quad.config.pb.Campaign): a
// latency campaign run by quadlab (services/lab). Every value is finite and within the ranges
// documented in campaign.proto. Obtain instances from parseCampaignConfig / loadCampaignConfig.

/// The most cases a campaign may expand to (all groups together). At 5 s per case offline
/// (about 0.03 s of CPU per classic run) that is minutes; in real time it is hours.
inline constexpr long kMaxCampaignCases = 10000;
/// Largest scenario duration [s].
inline constexpr double kMaxCampaignDuration = 600.0;
/// Largest repetitions per combination.
inline constexpr uint32_t kMaxRepetitions = 1000;

enum class CampaignMode {
  kDeterministic,  ///< offline common/sim, the delay in whole periods
  kRealtime,       ///< over DDS, the delay, jitter and loss injected on the controls
};

/// "deterministic" or "realtime".
const char* toString(CampaignMode mode);

struct CampaignScenario {
  Eigen::Matrix<double, 12, 1> x0;  ///< initial state (eq. (75) order); eq. (82) by default
  double duration_s;                ///< flight time of each case [s], in (0, 600]
  double rate_hz;                   ///< loop rate [Hz], in [1, 10000]
  double dt_s;                      ///< 1 / rate_hz [s]
  long steps;                       ///< duration_s * rate_hz, an integer >= 8
  long max_control_age_periods;     ///< realtime: plant.max_control_age_periods, 0 = per case
};

/// The criteria of a case; an empty optional is not checked.
struct PassCriteria {
  std::optional<double> max_attitude_deviation;   ///< [rad, rad/s], in [0, 1000]
  std::optional<double> max_final_attitude_norm;  ///< [rad, rad/s], in [0, 1000]
  bool no_failsafe = false;                       ///< no failsafe entry
  std::optional<double> max_loop_latency_p99_ms;  ///< [ms], in (0, 60000]; realtime only
};

/// One jitter or loss sweep value with its short label for tables ("none", "uniform:2ms", ...).
struct JitterValue {
  std::string label;
  impair::JitterConfig config;
  pb::Jitter message;  ///< as written in the spec (empty for "none")
};
struct LossValue {
  std::string label;
  impair::LossConfig config;
  pb::Loss message;  ///< as written in the spec (empty for "none")
};

struct CaseGroupConfig {
  std::string name;                           ///< [a-z0-9_]+, unique within the campaign
  std::vector<control::ControllerKind> laws;  ///< at least one, no law twice
  std::vector<NamedWeights> weights;          ///< at least one, names unique
  std::vector<long> delay_periods;            ///< at least one, each in [0, 10000] [periods]
  std::vector<JitterValue> jitter;            ///< at least one ("none" by default)
  std::vector<LossValue> loss;                ///< at least one ("none" by default)
  uint32_t repetitions;                       ///< in [1, 1000]; 1 in deterministic mode
  PassCriteria criteria;
  bool must_pass;
};

struct MarginTableConfig {
  std::vector<control::ControllerKind> laws;
  std::vector<NamedWeights> weights;
  long max_delay_periods;  ///< [periods], in [1, 10000]
  /// Realtime only: bisect the real-time margin up to this delay [ms], in (0, 10000].
  std::optional<double> realtime_max_delay_ms;
};

struct CampaignConfig {
  std::string name;  ///< [a-z0-9_]+
  CampaignMode mode;
  CampaignScenario scenario;
  std::vector<CaseGroupConfig> groups;  ///< at least one
  /// Path of the base system config as resolved against the campaign file's folder; "" for
  /// system.proto's defaults.
  std::string system_config_path;
  /// The base system config, validated (system.proto's defaults if none is named).
  SystemConfig system;
  /// Its schema message, as parsed (the REALTIME runner edits it per case).
  pb::SystemConfig system_message;
  uint64_t seed;
  std::optional<MarginTableConfig> margin;
  long total_cases;  ///< cases of all groups together, in [1, kMaxCampaignCases]
};

/// The three weight sets of eq. (81): q1_r100 (Q = I6, R = 100 I3), q1_r1, q100_r1.
std::vector<NamedWeights> paperWeightSets();

/// Parses protobuf text format (message quad.config.pb.Campaign) and validates it.
/// source_name prefixes error messages; base_dir resolves a relative system_config path ("" =
/// the current folder). The named system config is loaded and validated too (its errors carry
/// its own path). Throws ConfigError, one line per problem: "<source>: <field path> = <value>:
/// must be <allowed range>".
CampaignConfig parseCampaignConfig(const std::string& text, const std::string& source_name,
                                   const std::string& base_dir);

/// Reads the file at path and calls parseCampaignConfig(text, path, folder of path). Throws
/// ConfigError, including when the file cannot be read.
CampaignConfig loadCampaignConfig(const std::string& path);

}  // namespace quad::config
