#pragma once

#include <Eigen/Core>

#include "common/model/quadrotor.h"
#include "common/model/quadrotor_params.h"

namespace quad::model {

/// Attitude state x_I = [phi phidot theta thetadot psi psidot] of eq. (77) ([rad], [rad/s]) and
/// input u_I = [u2 u3 u4] of eq. (78).
using AttitudeState = Eigen::Matrix<double, 6, 1>;
using AttitudeMatrix = Eigen::Matrix<double, 6, 6>;
using AttitudeInputMatrix = Eigen::Matrix<double, 6, 3>;

/// The state-dependent coefficient (SDC) form of the attitude dynamics, eq. (79):
///   dx_I/dt = A(x_I) x_I + B u_I,   A(x_I) = A1 + A2(x_I)   (eq. (80)),
/// where A1 is the constant chain of three double integrators and A2(x_I) holds the
/// gyroscopic-coupling terms I1 psidot thetadot, I2 psidot phidot, I3 phidot thetadot. The
/// rotor-gyroscopic terms JR * omega_d of eq. (76) are omitted, as the paper's SDC form does:
/// A(x)x + Bu equals the attitude part of eq. (76) exactly when omega_d = 0. A2(x_I) is linear in
/// x_I: A2(x_I) = sum_k x_I(k) A2(e_k).
class AttitudeSdc {
 public:
  explicit AttitudeSdc(const QuadrotorParams& params);

  static AttitudeState attitude(const State& x) { return x.segment<6>(6); }

  const AttitudeMatrix& a1() const { return a1_; }
  AttitudeMatrix a2(const AttitudeState& xi) const;
  /// A2(x_I) x_I without forming the matrix (the same products, bit for bit).
  AttitudeState a2Times(const AttitudeState& xi) const;
  AttitudeMatrix a(const AttitudeState& xi) const { return a1_ + a2(xi); }
  const AttitudeInputMatrix& b() const { return b_; }

 private:
  double i1_, i2_, i3_;
  AttitudeMatrix a1_;
  AttitudeInputMatrix b_;
};

}  // namespace quad::model
