#include "common/control/altitude.h"

#include <gtest/gtest.h>

#include <cmath>

namespace quad::control {
namespace {

using model::State;

TEST(AltitudeChannel, HoverThrustAtTheOrigin) {
  const model::QuadrotorParams p;
  const AltitudeChannel alt(p, AltitudeConfig{});
  bool sat = true;
  EXPECT_NEAR(alt.thrust(State::Zero(), &sat), p.m * p.g, 1e-12);
  EXPECT_FALSE(sat);
}

TEST(AltitudeChannel, GainIsTheDoubleIntegratorLqr) {
  AltitudeConfig cfg;
  cfg.q_z = 4.0;
  cfg.q_zdot = 1.0;
  cfg.r = 0.25;
  const AltitudeChannel alt(model::QuadrotorParams{}, cfg);
  // K = [sqrt(q_z / r), sqrt((q_zdot + 2 sqrt(q_z r)) / r)].
  EXPECT_NEAR(alt.gain()(0), std::sqrt(4.0 / 0.25), 1e-12);
  EXPECT_NEAR(alt.gain()(1), std::sqrt((1.0 + 2.0 * std::sqrt(1.0)) / 0.25), 1e-12);
}

TEST(AltitudeChannel, CompensatesTiltAndPushesBackUp) {
  const model::QuadrotorParams p;
  const AltitudeChannel alt(p, AltitudeConfig{});
  State x = State::Zero();
  x(6) = 0.5;
  EXPECT_NEAR(alt.thrust(x), p.m * p.g / std::cos(0.5), 1e-12);
  x(6) = 0.0;
  x(4) = -1.0;  // below the target
  EXPECT_GT(alt.thrust(x), p.m * p.g);
}

TEST(AltitudeChannel, FadesThrustBeyondTheTiltFloorWithoutDividingByZero) {
  const model::QuadrotorParams p;
  AltitudeConfig cfg;
  cfg.min_tilt_cos = 0.5;
  const AltitudeChannel alt(p, cfg);
  State x = State::Zero();
  // Continuous at the floor.
  x(8) = std::acos(0.5);
  const double at_floor = alt.thrust(x);
  x(8) = std::acos(0.5) + 1e-9;
  EXPECT_NEAR(alt.thrust(x), at_floor, 1e-6);
  // theta = pi/2: no vertical component, thrust ~ 0, finite, flagged.
  x(8) = M_PI / 2;
  bool sat = false;
  const double u1 = alt.thrust(x, &sat);
  EXPECT_TRUE(std::isfinite(u1));
  EXPECT_NEAR(u1, 0.0, 1e-12);
  EXPECT_TRUE(sat);
  // Upside down: zero.
  x(8) = M_PI;
  EXPECT_EQ(alt.thrust(x), 0.0);
}

TEST(AltitudeChannel, ClampsToMaxThrust) {
  AltitudeConfig cfg;
  cfg.max_thrust = 6.0;
  const AltitudeChannel alt(model::QuadrotorParams{}, cfg);
  State x = State::Zero();
  x(4) = -100.0;
  bool sat = false;
  EXPECT_EQ(alt.thrust(x, &sat), 6.0);
  EXPECT_TRUE(sat);
}

TEST(AltitudeConfig, RejectsOutOfRangeFieldsByName) {
  AltitudeConfig cfg;
  cfg.min_tilt_cos = 0.0;
  try {
    validate(cfg);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("min_tilt_cos"), std::string::npos);
  }
  cfg = AltitudeConfig{};
  cfg.r = -1;
  EXPECT_THROW(validate(cfg), std::invalid_argument);
}

}  // namespace
}  // namespace quad::control
