// The deterministic control delay (common/sim/delay_line.h, SimulateOptions::delay_periods), the
// theoretical delay margin of the sampled loop (common/control/delay_margin.h) and the measured
// one (common/sim/delay_margin.h).
#include "common/control/delay_margin.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "common/control/sdre.h"
#include "common/sim/closed_loop.h"
#include "common/sim/delay_line.h"
#include "common/sim/delay_margin.h"

namespace quad {
namespace {

constexpr double kPi = 3.14159265358979323846;

control::SdreWeights weights(double q, double r) {
  control::SdreWeights w;
  w.q = q * Eigen::Matrix<double, 6, 6>::Identity();
  w.r = r * Eigen::Matrix3d::Identity();
  return w;
}

double spectralRadius(const Eigen::MatrixXd& m) {
  return Eigen::EigenSolver<Eigen::MatrixXd>(m, false).eigenvalues().cwiseAbs().maxCoeff();
}

/// x_k+1 = A_i x_k + gamma_i w_k-d, w_k = -k_i x_k, the other channels closed without delay: the
/// loop with channel i alone delayed by d periods, as one matrix over [x_k; w_k-1; ...; w_k-d].
Eigen::MatrixXd channelDelayed(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& gamma,
                               const Eigen::MatrixXd& k, int i, long d) {
  const long n = phi.rows();
  const Eigen::MatrixXd a = phi - gamma * k + gamma.col(i) * k.row(i);
  if (d == 0) return a - gamma.col(i) * k.row(i);
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n + d, n + d);
  m.topLeftCorner(n, n) = a;
  m.block(0, n + d - 1, n, 1) = gamma.col(i);              // w_k-d drives x_k+1
  m.block(n, 0, 1, n) = -k.row(i);                         // w_k = -k_i x_k
  for (long j = 1; j < d; ++j) m(n + j, n + j - 1) = 1.0;  // shift the older w
  return m;
}

// ---- DelayLine ---------------------------------------------------------------------------------

TEST(DelayLine, ReturnsEntryNMinusDAndTheFirstEntryBeforeThat) {
  for (const long d : {0L, 1L, 3L}) {
    sim::DelayLine<int> line(d);
    for (int n = 0; n < 20; ++n) {
      EXPECT_EQ(line.push(100 + n), 100 + static_cast<int>(std::max<long>(0, n - d)))
          << "d " << d << " n " << n;
      EXPECT_EQ(line.lastOutputIndex(), static_cast<uint64_t>(std::max<long>(0, n - d)));
    }
  }
}

TEST(DelayLine, RefusesADelayOutsideItsRange) {
  EXPECT_THROW(sim::DelayLine<int>(-1), std::invalid_argument);
  EXPECT_THROW(sim::DelayLine<int>(sim::kMaxDelayPeriods + 1), std::invalid_argument);
  EXPECT_NO_THROW(sim::DelayLine<int>(sim::kMaxDelayPeriods));
}

// ---- the delayed offline loop ------------------------------------------------------------------

TEST(DelayedSimulate, WithoutDelayEqualsTheUndelayedRunBitForBit) {
  const model::Quadrotor plant(model::QuadrotorParams{}, model::ActuatorModel::kIdeal);
  control::ClassicSdre a(model::QuadrotorParams{}, weights(1, 1), control::AltitudeConfig{});
  control::ClassicSdre b(model::QuadrotorParams{}, weights(1, 1), control::AltitudeConfig{});
  const sim::Trajectory plain = sim::simulate(plant, a, model::paperInitialState(), 1e-3, 200);
  const sim::Trajectory zero =
      sim::simulate(plant, b, model::paperInitialState(), 1e-3, 200, sim::SimulateOptions{});
  ASSERT_EQ(plain.x.size(), zero.x.size());
  for (std::size_t k = 0; k < plain.x.size(); ++k) {
    ASSERT_EQ(plain.x[k], zero.x[k]);
    ASSERT_EQ(plain.u[k], zero.u[k]);
    ASSERT_EQ(zero.answered[k], static_cast<long>(k));
  }
}

TEST(DelayedSimulate, AppliesTheControlOfTheStateDPeriodsEarlier) {
  // GIVEN the modified law, whose control depends on the state alone (no warm start)
  const model::QuadrotorParams p;
  const model::Quadrotor plant(p, model::ActuatorModel::kIdeal);
  control::ModifiedSdre law(p, weights(1, 1), control::AltitudeConfig{});
  control::ModifiedSdre reference(p, weights(1, 1), control::AltitudeConfig{});
  sim::SimulateOptions o;
  o.delay_periods = 5;
  // WHEN the loop flies with a delay of 5 periods
  const sim::Trajectory t = sim::simulate(plant, law, model::paperInitialState(), 1e-3, 100, o);
  // THEN row k's input is the law's control from row max(0, k - 5), and the states follow it
  for (std::size_t k = 0; k < t.x.size(); ++k) {
    const std::size_t from = k < 5 ? 0 : k - 5;
    ASSERT_EQ(t.answered[k], static_cast<long>(from));
    ASSERT_EQ(t.u[k], reference.compute(t.x[from]).u) << "row " << k;
    if (k + 1 < t.x.size()) {
      ASSERT_EQ(t.x[k + 1], plant.step(t.x[k], plant.actuate(t.u[k]), 1e-3));
    }
  }
}

TEST(DelayedSimulate, StopsAtTheFirstStateOutsideTheEnvelope) {
  const model::Quadrotor plant(model::QuadrotorParams{}, model::ActuatorModel::kIdeal);
  control::ModifiedSdre law(model::QuadrotorParams{}, weights(100, 1), control::AltitudeConfig{});
  model::StateEnvelope tight;
  tight.max_abs_angular_rate_radps = 0.5;  // eq. (82)'s recovery spins faster at once
  sim::SimulateOptions o;
  o.envelope = &tight;
  const sim::Trajectory t = sim::simulate(plant, law, model::paperInitialState(), 1e-3, 1000, o);
  EXPECT_TRUE(t.left_envelope);
  EXPECT_LT(t.x.size(), 1001u);
  for (const auto& x : t.x) EXPECT_FALSE(model::checkEnvelope(x, tight));
  o.delay_periods = sim::kMaxDelayPeriods + 1;
  EXPECT_THROW(sim::simulate(plant, law, model::paperInitialState(), 1e-3, 10, o),
               std::invalid_argument);
}

// ---- theoretical margin ------------------------------------------------------------------------

TEST(DelayMarginTheory, ScalarIntegratorMatchesTheAnalyticMargin) {
  // GIVEN xdot = u, u = -k x, sampled with ZOH at T: L(z) = kT / (z - 1)
  const double period = 1e-3;
  for (const double k : {5.0, 50.0, 500.0}) {
    Eigen::MatrixXd a(1, 1), b(1, 1), phi, gamma;
    a << 0.0;
    b << 1.0;
    control::zeroOrderHold(a, b, period, &phi, &gamma);
    const auto m =
        control::discreteLoopMargins(phi, gamma, Eigen::MatrixXd::Constant(1, 1, k), period);
    // THEN |L| = kT / (2 sin(theta/2)) = 1 at theta_c = 2 asin(kT/2), arg L = -(pi + theta)/2
    const double theta_c = 2.0 * std::asin(k * period / 2.0);
    const double pm = kPi / 2.0 - theta_c / 2.0;
    ASSERT_EQ(m.size(), 1u);
    ASSERT_TRUE(m[0].crosses);
    EXPECT_EQ(m[0].crossings, 1);
    EXPECT_NEAR(m[0].crossover_rad_s * period, theta_c, 1e-9 * theta_c);
    EXPECT_NEAR(m[0].phase_margin_rad, pm, 1e-9);
    EXPECT_NEAR(m[0].delay_margin_periods, pm / theta_c, 1e-7 * pm / theta_c);
    EXPECT_NEAR(m[0].delay_margin_s, period * pm / theta_c, 1e-7 * period * pm / theta_c);
  }
}

TEST(DelayMarginTheory, PredictsTheIntegerDelayAtWhichTheScalarLoopGoesUnstable) {
  const double period = 1e-3;
  for (const double k : {20.0, 150.0, 700.0}) {
    SCOPED_TRACE(k);
    const Eigen::MatrixXd phi = Eigen::MatrixXd::Identity(1, 1);
    const Eigen::MatrixXd gamma = Eigen::MatrixXd::Constant(1, 1, period);
    const Eigen::MatrixXd gain = Eigen::MatrixXd::Constant(1, 1, k);
    const auto m = control::discreteLoopMargins(phi, gamma, gain, period);
    const long d = m[0].critical_delay_periods;
    ASSERT_GE(d, 1);
    // The delayed loop's eigenvalues leave the unit disc exactly between d - 1 and d.
    EXPECT_LT(spectralRadius(channelDelayed(phi, gamma, gain, 0, d - 1)), 1.0);
    EXPECT_GE(spectralRadius(channelDelayed(phi, gamma, gain, 0, d)), 1.0);
  }
}

TEST(DelayMarginTheory, AMarginShrinksAsTheBandwidthGrows) {
  double previous = std::numeric_limits<double>::infinity();
  for (const double k : {1.0, 10.0, 100.0, 1000.0}) {
    const auto m = control::discreteLoopMargins(Eigen::MatrixXd::Identity(1, 1),
                                                Eigen::MatrixXd::Constant(1, 1, 1e-3),
                                                Eigen::MatrixXd::Constant(1, 1, k), 1e-3);
    EXPECT_LT(m[0].delay_margin_s, previous) << k;
    previous = m[0].delay_margin_s;
  }
  // The paper's weight sets: the faster the attitude loop, the smaller its margin.
  double last = std::numeric_limits<double>::infinity();
  for (const auto& [q, r] : {std::pair{1.0, 100.0}, {1.0, 1.0}, {100.0, 1.0}}) {
    control::ModifiedSdre law(model::QuadrotorParams{}, weights(q, r), control::AltitudeConfig{});
    const control::LawDelayMargin margin =
        control::lawDelayMargin(law, model::QuadrotorParams{}, control::DelayMarginOptions{});
    EXPECT_LT(margin.attitude_margin_periods, last) << "q " << q << " r " << r;
    EXPECT_GT(margin.attitude_margin_periods, 0.0);
    last = margin.attitude_margin_periods;
  }
}

TEST(DelayMarginTheory, EachQuadrotorChannelDelayedAloneGoesUnstableAtItsCriticalDelay) {
  // GIVEN the loop of both laws linearised at hover, at 1 kHz
  const model::QuadrotorParams p;
  for (const auto& [q, r] : {std::pair{1.0, 1.0}, {100.0, 1.0}}) {
    control::ClassicSdre law(p, weights(q, r), control::AltitudeConfig{});
    control::SampledLoopOptions so;
    const control::SampledLoopCheck loop = control::checkSampledLoop(law, p, so);
    Eigen::MatrixXd phi, gamma;
    control::zeroOrderHold(loop.a, loop.b, loop.period_s, &phi, &gamma);
    const auto margins = control::discreteLoopMargins(phi, gamma, loop.k, loop.period_s);
    // THEN each attitude channel delayed alone by its critical delay d has a pole outside the
    // unit disc, and by d - 1 none: the frequency-domain margin is the eigenvalue crossing
    for (int i = 1; i < 4; ++i) {
      SCOPED_TRACE("q " + std::to_string(q) + " channel u" + std::to_string(i + 1));
      const long d = margins[static_cast<std::size_t>(i)].critical_delay_periods;
      ASSERT_GE(d, 1);
      ASSERT_LE(d, 200);
      EXPECT_LT(spectralRadius(channelDelayed(phi, gamma, loop.k, i, d - 1)), 1.0);
      EXPECT_GE(spectralRadius(channelDelayed(phi, gamma, loop.k, i, d)), 1.0);
    }
  }
}

TEST(DelayMarginTheory, ALoopGainBelowOneHasNoCrossoverAndAnInfiniteMargin) {
  const auto m = control::discreteLoopMargins(Eigen::MatrixXd::Constant(1, 1, 0.5),
                                              Eigen::MatrixXd::Identity(1, 1),
                                              Eigen::MatrixXd::Constant(1, 1, 0.1), 1e-3);
  EXPECT_FALSE(m[0].crosses);
  EXPECT_TRUE(std::isinf(m[0].delay_margin_s));
  EXPECT_EQ(m[0].critical_delay_periods, -1);
}

TEST(DelayMarginTheory, RefusesMismatchedShapesAndBadPeriods) {
  const Eigen::MatrixXd i2 = Eigen::MatrixXd::Identity(2, 2);
  EXPECT_THROW(control::discreteLoopMargins(i2, Eigen::MatrixXd::Ones(3, 1),
                                            Eigen::MatrixXd::Ones(1, 2), 1e-3),
               std::invalid_argument);
  EXPECT_THROW(control::discreteLoopMargins(i2, Eigen::MatrixXd::Ones(2, 1),
                                            Eigen::MatrixXd::Ones(1, 2), 0.0),
               std::invalid_argument);
  EXPECT_THROW(control::discreteLoopMargins(i2, Eigen::MatrixXd::Ones(2, 1),
                                            Eigen::MatrixXd::Ones(1, 2), 1e-3, 10),
               std::invalid_argument);
}

// ---- measured margin ---------------------------------------------------------------------------

sim::Trajectory envelopeTrajectory(double growth_per_row) {
  sim::Trajectory t;
  for (int k = 0; k <= 400; ++k) {
    model::State x = model::State::Zero();
    x(6) = std::exp(growth_per_row * k) * std::cos(0.3 * k);
    t.x.push_back(x);
  }
  return t;
}

TEST(DelayMarginMeasured, ADecayingOscillationConvergesAndAGrowingOneDoesNot) {
  EXPECT_TRUE(sim::classifyConvergence(envelopeTrajectory(-0.01)).converging);
  EXPECT_FALSE(sim::classifyConvergence(envelopeTrajectory(0.001)).converging);
  sim::Trajectory left = envelopeTrajectory(-0.01);
  left.left_envelope = true;
  EXPECT_FALSE(sim::classifyConvergence(left).converging);
  left.x.resize(8);
  EXPECT_THROW(sim::classifyConvergence(left), std::invalid_argument);
}

TEST(DelayMarginMeasured, BisectionBracketsTheFirstDelayThatStopsConverging) {
  // GIVEN the fastest weight set of eq. (81) and the paper's scenario
  const model::QuadrotorParams p;
  const model::Quadrotor plant(p, model::ActuatorModel::kIdeal);
  control::ModifiedSdre law(p, weights(100, 1), control::AltitudeConfig{});
  sim::DelayScenario s;
  s.steps = 3000;
  // WHEN the margin is measured
  const sim::MeasuredMargin m = sim::measureDelayMargin(plant, law, s, 1000);
  // THEN d - 1 converges, d does not, and d is no more than a few periods beyond the theory
  ASSERT_TRUE(m.found);
  EXPECT_TRUE(m.undelayed_converges);
  EXPECT_EQ(m.last_converging, m.first_diverging - 1);
  EXPECT_TRUE(sim::runDelayed(plant, law, s, m.last_converging).converging);
  EXPECT_FALSE(sim::runDelayed(plant, law, s, m.first_diverging).converging);
  const control::LawDelayMargin theory =
      control::lawDelayMargin(law, p, control::DelayMarginOptions{});
  EXPECT_GE(m.first_diverging, 1);
  EXPECT_LE(m.first_diverging, 3 * theory.channels[1].critical_delay_periods + 3);
  EXPECT_THROW(sim::measureDelayMargin(plant, law, s, 0), std::invalid_argument);
}

}  // namespace
}  // namespace quad
