#pragma once

// Internal to quad_config: the parsing, range checks and message-to-struct conversions shared by
// the experiment loader (experiment_config.cc) and the system loader (system_config.cc), so that
// a field means and is checked the same in both files. Not part of the public API.

#include <google/protobuf/message.h>
#include <google/protobuf/repeated_field.h>

#include <array>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "common/config/experiment.pb.h"
#include "common/config/system.pb.h"
#include "common/control/weights.h"
#include "common/impair/impairment.h"
#include "common/model/quadrotor.h"
#include "common/model/quadrotor_params.h"
#include "common/model/state_envelope.h"

namespace quad::config::detail {

/// Shortest text that reads back as v ("nan", "inf", "-1", "0.001", "1e-05").
std::string formatDouble(double v);

/// "path[i]".
std::string indexed(const std::string& path, int i);

/// Checks values and records "<source>: <path> = <value>: must be <range>" for each violation.
class Validator {
 public:
  /// Messages without the "<source>: " prefix (runtime checks that have no file).
  Validator() = default;
  explicit Validator(std::string source) : source_(std::move(source)), prefixed_(true) {}

  void fail(const std::string& message);

  /// Records a violation unless ok; returns ok.
  bool require(const std::string& path, double v, bool ok, const std::string& range);
  bool positive(const std::string& path, double v);     ///< v > 0, finite
  bool nonNegative(const std::string& path, double v);  ///< v >= 0, finite
  bool finite(const std::string& path, double v);
  bool openClosed(const std::string& path, double v, double lo, double hi);  ///< lo < v <= hi
  bool closed(const std::string& path, double v, double lo, double hi);      ///< lo <= v <= hi

  const std::vector<std::string>& errors() const { return errors_; }

 private:
  std::string source_;
  bool prefixed_ = false;
  std::vector<std::string> errors_;
};

/// Throws ConfigError whose what() is the errors, one per line.
[[noreturn]] void throwErrors(const std::vector<std::string>& errors);

/// Parses protobuf text format into msg, rejecting unknown fields and extensions. Throws
/// ConfigError with "<source>:<line>:<col>: <message>" lines on syntax errors.
void parseText(const std::string& text, const std::string& source, google::protobuf::Message* msg);

/// A config file longer than this is refused (e.g. /dev/zero given as a config) [bytes].
inline constexpr std::size_t kMaxConfigFileBytes = std::size_t{1} << 20;

/// The whole file at path. Throws ConfigError "<path>: cannot read <what>: <reason>" when it
/// cannot be opened, is a directory, fails to read (EIO) or is longer than kMaxConfigFileBytes.
std::string readConfigFile(const std::string& path, const std::string& what);

/// QuadrotorParams block at path (e.g. "params").
quad::model::QuadrotorParams convertParams(const pb::QuadrotorParams& p, const std::string& path,
                                           Validator& v);

/// Actuator enum at path (e.g. "actuator").
quad::model::ActuatorModel convertActuator(pb::ActuatorModel a, const std::string& path,
                                           Validator& v);

/// AltitudeChannel block at path (e.g. "altitude", "controller.altitude").
quad::control::AltitudeConfig convertAltitude(const pb::AltitudeChannel& a, const std::string& path,
                                              Validator& v);

/// Physical ranges of a configured initial state: |position| <= 1000 m, |velocity| <= 50 m/s,
/// |Euler angle| <= pi rad, |Euler-angle rate| <= 50 rad/s.
inline constexpr double kMaxInitialPosition = 1000.0;   // [m]
inline constexpr double kMaxInitialVelocity = 50.0;     // [m/s]
inline constexpr double kMaxInitialAngularRate = 50.0;  // [rad/s]

/// Initial state at path: 0 values give eq. (82), otherwise exactly 12 values within the
/// physical ranges above (NaN and infinities fail them).
quad::model::State convertInitialState(const google::protobuf::RepeatedField<double>& values,
                                       const std::string& path, Validator& v);

/// StateEnvelope block at path (e.g. "plant.state_envelope"): each bound in (0, 1e9].
quad::model::StateEnvelope convertStateEnvelope(const pb::StateEnvelope& e, const std::string& path,
                                                Validator& v);

/// Checks that x0 (at path, e.g. "plant.initial_state") lies inside `envelope` (at
/// envelope_path): one message per component outside, naming the component, its value and the
/// bound.
void checkInsideEnvelope(const quad::model::State& x0, const std::string& path,
                         const quad::model::StateEnvelope& envelope,
                         const std::string& envelope_path, Validator& v);

/// True if name matches [a-z0-9_]+.
bool isValidName(const std::string& name);

/// Checks Weights.name at path (e.g. "weights[0].name"): when required it must be present and
/// non-empty; when present it must match [a-z0-9_]+. Returns true if the name is usable.
bool checkWeightName(const pb::Weights& w, const std::string& path, bool required, Validator& v);

/// Diagonals of Q (6) and R (3).
struct WeightDiagonals {
  std::array<double, 6> q;
  std::array<double, 3> r;
};

/// Checks nq (1 or 6) Q values at qpath and nr (1 or 3) R values at rpath: each finite, q >= 0
/// and not all zero, with 6 values the angle entries 0, 2, 4 > 0; r > 0. Returns them expanded
/// to full diagonals (a single value repeated); entries of a wrongly sized list are 1.
WeightDiagonals convertWeightDiagonals(const double* q, int nq, const std::string& qpath,
                                       const double* r, int nr, const std::string& rpath,
                                       Validator& v);

/// Q = diag(d.q), R = diag(d.r). No checks.
quad::control::SdreWeights toSdreWeights(const WeightDiagonals& d);

/// Jitter block at path (e.g. "injection.control_to_plant.jitter"), ranges of system.proto.
impair::JitterConfig convertJitter(const pb::Jitter& j, const std::string& path, Validator& v);

/// Loss block at path (e.g. "injection.control_to_plant.loss"), ranges of system.proto.
impair::LossConfig convertLoss(const pb::Loss& loss, const std::string& path, Validator& v);

}  // namespace quad::config::detail
