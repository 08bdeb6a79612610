#pragma once

#include <Eigen/Core>

#include "common/model/quadrotor_params.h"

namespace quad::model {

/// Full state of eq. (75): [x xdot y ydot z zdot phi phidot theta thetadot psi psidot],
/// positions [m] in the world frame (z up), velocities [m/s], Euler angles [rad] (Z-Y-X
/// convention of eq. (67)), Euler-angle rates [rad/s].
using State = Eigen::Matrix<double, 12, 1>;
/// Input of eq. (71): u1 collective thrust [N]; u2, u3 rotor-thrust differences [N] (roll and
/// pitch torque is l*u2, l*u3 [N m]); u4 drag-torque sum [N m] (entering yaw as l*u4/Iz, as
/// eq. (73) of the paper writes it).
using Input = Eigen::Vector4d;

/// The plant's limits on a commanded input: every u_i finite with |u_i| <= kMaxAbsCommand
/// [N or N m], and u1 >= 0 [N]. A control beyond them is a broken controller and rejected
/// (services/plant/control_classifier.h); a law is accepted only if it commands within them
/// (common/control/sampled_loop.h).
inline constexpr double kMaxAbsCommand = 1e6;

/// The initial state of the paper's experiment, eq. (82): phi = pi/4, theta = pi/2,
/// psi = 3pi/4 [rad], every rate, position and velocity zero.
inline State paperInitialState() {
  constexpr double kPi = 3.14159265358979323846;
  State x = State::Zero();
  x(6) = kPi / 4;
  x(8) = kPi / 2;
  x(10) = 3 * kPi / 4;
  return x;
}

/// What the actuators actually deliver for a commanded input.
struct Actuation {
  Input u = Input::Zero();                          ///< applied input (equals the command if ideal)
  Eigen::Vector4d omega = Eigen::Vector4d::Zero();  ///< rotor speeds [rad/s] (rotor model)
  double omega_d = 0.0;           ///< relative rotor speed w2 + w4 - w1 - w3 of eq. (72) [rad/s]
  bool saturated = false;         ///< true when a rotor speed was clamped to its limits
  bool command_rejected = false;  ///< true when a non-finite command was replaced by zero input
};

/// The quadrotor rigid body of eqs. (68)-(76) with an actuator model.
class Quadrotor {
 public:
  /// @throws std::invalid_argument if a parameter is out of range (see validate()).
  Quadrotor(const QuadrotorParams& params, ActuatorModel actuator);

  const QuadrotorParams& params() const { return params_; }
  ActuatorModel actuator() const { return actuator_; }

  /// Maps a commanded input to the applied one. Ideal: unchanged, omega_d = 0. Rotor: squared
  /// rotor speeds from the inverse of eq. (71), clamped to [omega_min^2, omega_max^2], the input
  /// recomputed from the clamped speeds (the squared speeds are clamped before anything can
  /// overflow, so any finite command gives a finite result). A non-finite command is replaced
  /// by zero input and flagged in command_rejected.
  Actuation actuate(const Input& u_command) const;

  /// State derivative of eq. (76) for an applied input and relative rotor speed omega_d [rad/s].
  State derivative(const State& x, const Input& u, double omega_d) const;

  /// One classic fourth-order Runge-Kutta step of length dt [s], with the actuation held
  /// constant over the step (zero-order hold).
  State step(const State& x, const Actuation& actuation, double dt) const;

 private:
  QuadrotorParams params_;
  ActuatorModel actuator_;
};

}  // namespace quad::model
