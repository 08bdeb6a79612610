#include "common/control/altitude.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "common/math/care.h"

namespace quad::control {

void validate(const AltitudeConfig& a) {
  auto fail = [](const char* field, double v, const char* rule) {
    throw std::invalid_argument(std::string("altitude ") + field + " = " + std::to_string(v) +
                                ": " + rule);
  };
  if (!(std::isfinite(a.q_z) && a.q_z > 0.0)) fail("q_z", a.q_z, "must be > 0");
  if (!(std::isfinite(a.q_zdot) && a.q_zdot >= 0.0)) fail("q_zdot", a.q_zdot, "must be >= 0");
  if (!(std::isfinite(a.r) && a.r > 0.0)) fail("r", a.r, "must be > 0");
  if (!(a.min_tilt_cos > 0.0 && a.min_tilt_cos <= 1.0)) {
    fail("min_tilt_cos", a.min_tilt_cos, "must be in (0, 1]");
  }
  if (!(std::isfinite(a.max_thrust) && a.max_thrust > 0.0)) {
    fail("max_thrust", a.max_thrust, "must be > 0 [N]");
  }
}

AltitudeChannel::AltitudeChannel(const model::QuadrotorParams& params, const AltitudeConfig& config)
    : m_(params.m), g_(params.g), config_(config) {
  model::validate(params);
  validate(config);
  Eigen::Matrix2d a;
  a << 0.0, 1.0, 0.0, 0.0;
  const Eigen::Vector2d b(0.0, 1.0);
  const Eigen::Matrix2d q = Eigen::Vector2d(config.q_z, config.q_zdot).asDiagonal();
  Eigen::Matrix<double, 1, 1> r;
  r << config.r;
  gain_ = math::CareSolver<2, 1>().solve(a, b, q, r).k;
}

double AltitudeChannel::thrust(const model::State& x, bool* saturated) const {
  const double v = -gain_.dot(Eigen::Vector2d(x(4), x(5)));  // commanded z'' [m/s^2]
  const double c = std::cos(x(6)) * std::cos(x(8));
  const double wanted = m_ * (g_ + v);  // vertical force the LQR asks for [N]
  double u1 = 0.0;
  bool clamped = true;
  if (c >= config_.min_tilt_cos) {
    u1 = wanted / c;
    clamped = false;
  } else if (c > 0.0) {
    // Beyond the tilt floor the thrust fades linearly to zero at 90 degrees (continuous at
    // both ends) instead of growing like 1/c and throwing the vehicle sideways.
    u1 = wanted * c / (config_.min_tilt_cos * config_.min_tilt_cos);
  }
  const double limited = std::clamp(u1, 0.0, config_.max_thrust);
  clamped = clamped || limited != u1;
  u1 = limited;
  if (saturated != nullptr) *saturated = clamped;
  return u1;
}

}  // namespace quad::control
