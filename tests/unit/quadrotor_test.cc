// Model tests: the SDC factorization against the dynamics, equilibria, the actuator models and
// the integrator's order of accuracy.
#include "common/model/quadrotor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/model/attitude_sdc.h"

namespace quad::model {
namespace {

State randomState(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  State x;
  for (int i = 0; i < 12; ++i) x(i) = u(rng);
  return x;
}

TEST(AttitudeSdc, ReproducesTheAttitudeDynamicsWhenOmegaDIsZero) {
  // GIVEN random states and inputs WHEN the SDC form is evaluated THEN A(x) x_I + B u_I equals
  // the attitude rows of eq. (76) with omega_d = 0.
  const QuadrotorParams p;
  const Quadrotor plant(p, ActuatorModel::kIdeal);
  const AttitudeSdc sdc(p);
  std::mt19937 rng(1);
  for (int trial = 0; trial < 100; ++trial) {
    const State x = randomState(rng);
    const Input u = Input::Random() * 5.0;
    const AttitudeState xi = AttitudeSdc::attitude(x);
    const AttitudeState sdc_rate = sdc.a(xi) * xi + sdc.b() * u.tail<3>();
    const State f = plant.derivative(x, u, 0.0);
    EXPECT_LE((sdc_rate - f.segment<6>(6)).norm(), 1e-12 * (1.0 + f.norm()));
  }
}

TEST(AttitudeSdc, A2IsLinearInTheStateAndA2TimesEqualsTheMatrixProduct) {
  // GIVEN random attitude states WHEN A2 is evaluated THEN A2(x) = sum_k x(k) A2(e_k) (the
  // linearity the modified law's cancellation diagnostic relies on) and a2Times(x) is A2(x) x
  // bit for bit (the modified law's trajectory does not depend on which one it uses).
  const AttitudeSdc sdc(QuadrotorParams{});
  std::mt19937 rng(3);
  for (int trial = 0; trial < 100; ++trial) {
    const AttitudeState xi = AttitudeSdc::attitude(randomState(rng));
    AttitudeMatrix sum = AttitudeMatrix::Zero();
    for (int k = 0; k < 6; ++k) sum += xi(k) * sdc.a2(AttitudeState::Unit(k));
    EXPECT_LE((sdc.a2(xi) - sum).cwiseAbs().maxCoeff(), 1e-15 * (1.0 + xi.squaredNorm()));
    const AttitudeState product = sdc.a2(xi) * xi;
    EXPECT_EQ(sdc.a2Times(xi), product);
  }
}

TEST(AttitudeSdc, SplitsIntoConstantAndStateDependentParts) {
  const AttitudeSdc sdc(QuadrotorParams{});
  std::mt19937 rng(2);
  const AttitudeState xi = AttitudeSdc::attitude(randomState(rng));
  EXPECT_EQ(sdc.a(xi), sdc.a1() + sdc.a2(xi));
  EXPECT_EQ(sdc.a2(AttitudeState::Zero()), AttitudeMatrix::Zero());
  // A1 is three double integrators; A2 only touches the acceleration rows (matched with B).
  for (int row : {0, 2, 4}) EXPECT_EQ(sdc.a2(xi).row(row).norm(), 0.0);
}

TEST(Quadrotor, HoverIsAnEquilibrium) {
  const QuadrotorParams p;
  const Quadrotor plant(p, ActuatorModel::kIdeal);
  const State dx = plant.derivative(State::Zero(), Input(p.m * p.g, 0, 0, 0), 0.0);
  EXPECT_LE(dx.norm(), 1e-15);
}

TEST(Quadrotor, RotorModelReproducesAFeasibleCommandExactly) {
  const QuadrotorParams p;
  const Quadrotor rotor(p, ActuatorModel::kRotor);
  const Input u(p.m * p.g, 0.2, -0.1, 0.005);
  const Actuation a = rotor.actuate(u);
  EXPECT_FALSE(a.saturated);
  EXPECT_LE((a.u - u).norm(), 1e-12);
  // Eq. (71) from the rotor speeds, and omega_d of eq. (72).
  const Eigen::Vector4d s = a.omega.cwiseAbs2();
  EXPECT_NEAR(p.b * s.sum(), u(0), 1e-12);
  EXPECT_NEAR(a.omega_d, a.omega(1) + a.omega(3) - a.omega(0) - a.omega(2), 1e-12);
}

TEST(Quadrotor, RotorModelSaturatesThePapersInitialTorquesWithoutNaN) {
  const QuadrotorParams p;
  const Quadrotor rotor(p, ActuatorModel::kRotor);
  for (const Input& u :
       {Input(4.9, -20.0, 30.0, -5.0), Input(-1.0, 0, 0, 0), Input(1e9, 1e9, -1e9, 1e9),
        Input(1e308, -1e308, 1e308, -1e308), Input(std::nan(""), 0, 0, 0)}) {
    const Actuation a = rotor.actuate(u);
    EXPECT_TRUE(a.u.allFinite());
    EXPECT_TRUE(std::isfinite(a.omega_d));
    EXPECT_GE(a.omega.minCoeff(), p.omega_min);
    EXPECT_LE(a.omega.maxCoeff(), p.omega_max + 1e-9);
    EXPECT_LE(a.u(0), 4.0 * p.b * p.omega_max * p.omega_max + 1e-9);
  }
  EXPECT_TRUE(rotor.actuate(Input(4.9, -20.0, 30.0, -5.0)).saturated);
  EXPECT_TRUE(rotor.actuate(Input(std::nan(""), 0, 0, 0)).command_rejected);
  EXPECT_FALSE(rotor.actuate(Input(4.9, 0, 0, 0)).command_rejected);
}

TEST(Quadrotor, GyroscopicTermsActOnlyThroughOmegaD) {
  const QuadrotorParams p;
  const Quadrotor plant(p, ActuatorModel::kRotor);
  State x = State::Zero();
  x(7) = 0.5;   // phidot
  x(9) = -0.3;  // thetadot
  const Input u = Input::Zero();
  const State with = plant.derivative(x, u, 10.0), without = plant.derivative(x, u, 0.0);
  EXPECT_NEAR(with(7) - without(7), -p.jr / p.ix * x(9) * 10.0, 1e-12);
  EXPECT_NEAR(with(9) - without(9), p.jr / p.iy * x(7) * 10.0, 1e-12);
  EXPECT_EQ(with(11), without(11));
}

TEST(Quadrotor, IdealActuatorPassesTheCommandThrough) {
  const Quadrotor plant(QuadrotorParams{}, ActuatorModel::kIdeal);
  const Input u(100.0, -50.0, 20.0, 3.0);
  const Actuation a = plant.actuate(u);
  EXPECT_EQ(a.u, u);
  EXPECT_EQ(a.omega_d, 0.0);
  EXPECT_FALSE(a.saturated);
  const Actuation nan_cmd = plant.actuate(Input(0, std::nan(""), 0, 0));
  EXPECT_TRUE(nan_cmd.command_rejected);
  EXPECT_EQ(nan_cmd.u, Input::Zero());
}

TEST(Rk4, IsExactForFreeFall) {
  // u = 0: z = -g t^2 / 2 is a polynomial of degree 2, which RK4 integrates exactly.
  const QuadrotorParams p;
  const Quadrotor plant(p, ActuatorModel::kIdeal);
  State x = State::Zero();
  for (int k = 0; k < 100; ++k) x = plant.step(x, plant.actuate(Input::Zero()), 0.01);
  EXPECT_NEAR(x(4), -0.5 * p.g * 1.0, 1e-12);
  EXPECT_NEAR(x(5), -p.g, 1e-12);
}

TEST(Rk4, ConvergesWithFourthOrder) {
  const QuadrotorParams p;
  const Quadrotor plant(p, ActuatorModel::kRotor);
  State x0 = State::Zero();
  x0(6) = 0.4;
  x0(7) = 2.0;
  x0(9) = -1.5;
  x0(11) = 1.0;
  const Actuation act = plant.actuate(Input(6.0, 0.3, -0.2, 0.01));
  auto run = [&](double dt) {
    State x = x0;
    const int n = static_cast<int>(std::lround(1.0 / dt));
    for (int k = 0; k < n; ++k) x = plant.step(x, act, dt);
    return x;
  };
  const State ref = run(1e-4);
  const double e1 = (run(0.02) - ref).norm(), e2 = (run(0.01) - ref).norm();
  EXPECT_GT(e1 / e2, 12.0);  // 2^4 = 16 for a fourth-order method
  EXPECT_LT(e1 / e2, 20.0);
}

TEST(QuadrotorParams, RejectsOutOfRangeValuesNamingTheField) {
  QuadrotorParams p;
  p.ix = 0.0;
  try {
    Quadrotor plant(p, ActuatorModel::kIdeal);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ix"), std::string::npos) << e.what();
  }
  p = QuadrotorParams{};
  p.omega_max = p.omega_min;
  EXPECT_THROW(validate(p), std::invalid_argument);
  p = QuadrotorParams{};
  p.m = std::nan("");
  EXPECT_THROW(validate(p), std::invalid_argument);
}

}  // namespace
}  // namespace quad::model
