#pragma once

// The physically possible envelope of the 12-state quadrotor of eq. (75): the plant refuses to
// publish (or start from) a state outside it. A state outside it is numerical divergence (after
// controls far beyond what the vehicle can produce), never a flight: the bounds are far beyond
// anything the model flies, and every bound also stops the non-finite values that would follow.

#include <string>

#include "common/model/quadrotor.h"

namespace quad::model {

/// Bounds on |x_i| of eq. (75). Defaults as in common/config/system.proto (StateEnvelope). Every
/// bound must be finite and > 0 (validate()).
struct StateEnvelope {
  double max_abs_position_m = 1e6;          ///< |x|, |y|, |z| [m]
  double max_abs_velocity_mps = 1e3;        ///< |xdot|, |ydot|, |zdot| [m/s]
  /// |phi|, |theta|, |psi| [rad]. The angles are not wrapped, so this bounds the turns made.
  /// The model of eq. (73) has no singularity at |theta| = pi/2 (it takes the Euler-angle rates
  /// for the body rates; eq. (82) starts there), so the bound may lie beyond it.
  double max_abs_angle_rad = 20.0;
  double max_abs_angular_rate_radps = 200.0;  ///< |phidot|, |thetadot|, |psidot| [rad/s]
};

/// Throws std::invalid_argument naming the first bound that is not finite and > 0.
void validate(const StateEnvelope& e);

/// Name of state x_i of eq. (75) for messages ("x", "xdot", ..., "psidot"); "?" outside 0..11.
const char* stateName(int i);

/// The first component of a state outside the envelope.
struct EnvelopeViolation {
  int index = -1;      ///< 0..11, -1: none (the state is inside)
  double value = 0.0;  ///< x_index (may be NaN or inf)
  double limit = 0.0;  ///< the bound on |x_index|
  explicit operator bool() const { return index >= 0; }
};

/// The first i with x_i not finite or |x_i| > its bound; none (index -1) if x is inside.
/// Pure, no allocation.
EnvelopeViolation checkEnvelope(const State& x, const StateEnvelope& e);

/// The unit of state x_i ("m", "m/s", "rad", "rad/s").
const char* stateUnit(int i);

/// "x[7] (phidot) = 3.3e+04 rad/s: must be finite and |phidot| <= 200 rad/s" (empty if none).
std::string describe(const EnvelopeViolation& v);

}  // namespace quad::model
