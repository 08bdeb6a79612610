#include "common/model/quadrotor.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace quad::model {

namespace {
void require(bool ok, const char* field, double value, const char* rule) {
  if (!ok) {
    throw std::invalid_argument(std::string("quadrotor parameter ") + field + " = " +
                                std::to_string(value) + ": " + rule);
  }
}
}  // namespace

void validate(const QuadrotorParams& p) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  require(positive(p.g), "g", p.g, "must be > 0 [m/s^2]");
  require(positive(p.m), "m", p.m, "must be > 0 [kg]");
  require(positive(p.l), "l", p.l, "must be > 0 [m]");
  require(positive(p.ix), "ix", p.ix, "must be > 0 [kg m^2]");
  require(positive(p.iy), "iy", p.iy, "must be > 0 [kg m^2]");
  require(positive(p.iz), "iz", p.iz, "must be > 0 [kg m^2]");
  require(std::isfinite(p.jr) && p.jr >= 0.0, "jr", p.jr, "must be >= 0 [kg m^2]");
  require(positive(p.b), "b", p.b, "must be > 0 [N s^2]");
  require(positive(p.d), "d", p.d, "must be > 0 [N m s^2]");
  require(std::isfinite(p.omega_min) && p.omega_min >= 0.0, "omega_min", p.omega_min,
          "must be >= 0 [rad/s]");
  require(std::isfinite(p.omega_max) && p.omega_max > p.omega_min, "omega_max", p.omega_max,
          "must be finite and > omega_min [rad/s]");
}

Quadrotor::Quadrotor(const QuadrotorParams& params, ActuatorModel actuator)
    : params_(params), actuator_(actuator) {
  validate(params_);
}

Actuation Quadrotor::actuate(const Input& u_command) const {
  Actuation out;
  out.command_rejected = !u_command.allFinite();
  Input u = out.command_rejected ? Input::Zero() : u_command;
  if (actuator_ == ActuatorModel::kIdeal) {
    out.u = u;
    return out;
  }
  // No rotor can give more than 4 b omega_max^2 [N] (or d-weighted torque); clamping the command
  // to a wide multiple of that first keeps the sums below from overflowing to inf - inf.
  const double limit =
      1e3 * 4.0 * std::max(params_.b, params_.d) * params_.omega_max * params_.omega_max;
  for (int i = 0; i < 4; ++i) {
    const double c = std::clamp(u(i), -limit, limit);
    if (c != u(i)) out.saturated = true;
    u(i) = c;
  }
  // Inverse of eq. (71) in the squared speeds s_i = w_i^2.
  const double total = u(0) / params_.b;    // s1 + s2 + s3 + s4
  const double yaw = u(3) / params_.d;      // s2 + s4 - s1 - s3
  const double even = 0.5 * (total + yaw);  // s2 + s4
  const double odd = 0.5 * (total - yaw);   // s1 + s3
  Eigen::Vector4d s;
  s(0) = 0.5 * (odd - u(2) / params_.b);
  s(2) = 0.5 * (odd + u(2) / params_.b);
  s(1) = 0.5 * (even - u(1) / params_.b);
  s(3) = 0.5 * (even + u(1) / params_.b);
  const double s_min = params_.omega_min * params_.omega_min;
  const double s_max = params_.omega_max * params_.omega_max;
  for (int i = 0; i < 4; ++i) {
    const double clamped = std::clamp(s(i), s_min, s_max);
    if (clamped != s(i)) out.saturated = true;
    s(i) = clamped;
    out.omega(i) = std::sqrt(s(i));
  }
  out.u(0) = params_.b * s.sum();
  out.u(1) = params_.b * (s(3) - s(1));
  out.u(2) = params_.b * (s(2) - s(0));
  out.u(3) = params_.d * (s(1) + s(3) - s(0) - s(2));
  out.omega_d = out.omega(1) + out.omega(3) - out.omega(0) - out.omega(2);
  return out;
}

State Quadrotor::derivative(const State& x, const Input& u, double omega_d) const {
  const QuadrotorParams& p = params_;
  const double cphi = std::cos(x(6)), sphi = std::sin(x(6));
  const double ctheta = std::cos(x(8)), stheta = std::sin(x(8));
  const double cpsi = std::cos(x(10)), spsi = std::sin(x(10));
  const double i1 = (p.iy - p.iz) / p.ix;
  const double i2 = (p.iz - p.ix) / p.iy;
  const double i3 = (p.ix - p.iy) / p.iz;
  const double thrust_acc = u(0) / p.m;
  State dx;
  dx(0) = x(1);
  dx(1) = (cphi * stheta * cpsi + sphi * spsi) * thrust_acc;
  dx(2) = x(3);
  dx(3) = (cphi * stheta * spsi - sphi * cpsi) * thrust_acc;
  dx(4) = x(5);
  dx(5) = -p.g + cphi * ctheta * thrust_acc;
  dx(6) = x(7);
  dx(7) = x(11) * x(9) * i1 - p.jr / p.ix * x(9) * omega_d + p.l / p.ix * u(1);
  dx(8) = x(9);
  dx(9) = x(11) * x(7) * i2 + p.jr / p.iy * x(7) * omega_d + p.l / p.iy * u(2);
  dx(10) = x(11);
  dx(11) = x(9) * x(7) * i3 + p.l / p.iz * u(3);
  return dx;
}

State Quadrotor::step(const State& x, const Actuation& a, double dt) const {
  const State k1 = derivative(x, a.u, a.omega_d);
  const State k2 = derivative(x + 0.5 * dt * k1, a.u, a.omega_d);
  const State k3 = derivative(x + 0.5 * dt * k2, a.u, a.omega_d);
  const State k4 = derivative(x + dt * k3, a.u, a.omega_d);
  return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

}  // namespace quad::model
