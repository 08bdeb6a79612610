#include "common/model/attitude_sdc.h"

namespace quad::model {

AttitudeSdc::AttitudeSdc(const QuadrotorParams& p)
    : i1_((p.iy - p.iz) / p.ix), i2_((p.iz - p.ix) / p.iy), i3_((p.ix - p.iy) / p.iz) {
  validate(p);
  a1_.setZero();
  a1_(0, 1) = 1.0;
  a1_(2, 3) = 1.0;
  a1_(4, 5) = 1.0;
  b_.setZero();
  b_(1, 0) = p.l / p.ix;
  b_(3, 1) = p.l / p.iy;
  b_(5, 2) = p.l / p.iz;
}

AttitudeMatrix AttitudeSdc::a2(const AttitudeState& xi) const {
  // Indices into x_I: 1 = phidot (x8), 3 = thetadot (x10), 5 = psidot (x12).
  AttitudeMatrix m = AttitudeMatrix::Zero();
  m(1, 3) = xi(5) * i1_;  // phi''   = I1 psidot thetadot
  m(3, 1) = xi(5) * i2_;  // theta'' = I2 psidot phidot
  m(5, 3) = xi(1) * i3_;  // psi''   = I3 phidot thetadot
  return m;
}

AttitudeState AttitudeSdc::a2Times(const AttitudeState& xi) const {
  AttitudeState v = AttitudeState::Zero();
  v(1) = (xi(5) * i1_) * xi(3);
  v(3) = (xi(5) * i2_) * xi(1);
  v(5) = (xi(1) * i3_) * xi(3);
  return v;
}

}  // namespace quad::model
