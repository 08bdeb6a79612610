#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/config/config_error.h"
#include "common/control/weights.h"
#include "common/model/quadrotor_params.h"

namespace quad::config {

/// One attitude weight set of eq. (81), with the identifier used in output file names.
struct NamedWeights {
  std::string name;  ///< matches [a-z0-9_]+, unique within ExperimentConfig::weights
  quad::control::SdreWeights weights;
};

/// Time integration of the closed loop.
struct SimulationConfig {
  double duration_s;  ///< simulated time [s], in (0, 3600]
  double dt_s;        ///< step [s], in (0, 0.1]
  long steps;         ///< duration_s / dt_s, an integer in [1, 1e6]
  /// Initial state [x xdot y ydot z zdot phi phidot theta thetadot psi psidot]
  /// ([m], [m/s], [rad], [rad/s]); eq. (82) unless configured.
  Eigen::Matrix<double, 12, 1> x0;
  long delay_periods;  ///< control delay [steps], in [0, 10000] (sim::SimulateOptions)
};

/// The validated configuration of the offline experiment (section 5 of the paper). Every value
/// is finite and within the ranges documented in common/config/experiment.proto.
struct ExperimentConfig {
  quad::model::QuadrotorParams params;
  quad::model::ActuatorModel actuator;
  std::vector<NamedWeights> weights;  ///< at least one
  quad::control::AltitudeConfig altitude;
  SimulationConfig simulation;
};

/// Parses protobuf text format (message quad.config.pb.ExperimentConfig) and validates it.
/// source_name is only used to prefix error messages. Throws ConfigError.
ExperimentConfig parseExperimentConfig(const std::string& text, const std::string& source_name);

/// Reads the file at path and calls parseExperimentConfig(text, path). Throws ConfigError,
/// including when the file cannot be read.
ExperimentConfig loadExperimentConfig(const std::string& path);

}  // namespace quad::config
