#pragma once

#include <Eigen/Core>

#include "common/control/weights.h"
#include "common/model/quadrotor.h"

namespace quad::control {

/// Gravity-compensated thrust with an LQR on [z zdot]; see AltitudeConfig for the law and its
/// saturation. Regulates z to 0 [m].
class AltitudeChannel {
 public:
  /// @throws std::invalid_argument on an invalid config or parameters.
  AltitudeChannel(const model::QuadrotorParams& params, const AltitudeConfig& config);

  /// u1 [N] for state x; `saturated` (optional) reports a clamp or the tilt floor in effect.
  double thrust(const model::State& x, bool* saturated = nullptr) const;
  /// LQR gain on [z zdot] for the commanded vertical acceleration [1/s^2, 1/s].
  const Eigen::RowVector2d& gain() const { return gain_; }

 private:
  double m_, g_;
  AltitudeConfig config_;
  Eigen::RowVector2d gain_;
};

}  // namespace quad::control
