// The sampled-loop acceptance of a weight set (common/control/sampled_loop.h): the linearisation
// at hover, the spectral radius of the zero-order-hold loop with and without a period of delay,
// its margin, and the control from the initial state.
#include "common/control/sampled_loop.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "common/control/sdre.h"

namespace quad::control {
namespace {

using ::testing::HasSubstr;

SdreWeights weights(double q, double r) {
  SdreWeights w;
  w.q = q * Eigen::Matrix<double, 6, 6>::Identity();
  w.r = r * Eigen::Matrix3d::Identity();
  return w;
}

SampledLoopCheck check(Controller& law, double rate_hz, double fraction = 0.5) {
  SampledLoopOptions o;
  o.rate_hz = rate_hz;
  o.min_decay_fraction = fraction;
  return checkSampledLoop(law, model::QuadrotorParams{}, o);
}

SampledLoopCheck checkClassic(double q, double r, double rate_hz, double fraction = 0.5) {
  ClassicSdre law(model::QuadrotorParams{}, weights(q, r), AltitudeConfig{});
  return check(law, rate_hz, fraction);
}

TEST(SampledLoop, LinearisesThePlantAndTheLawAtHover) {
  const model::QuadrotorParams p;
  ClassicSdre classic(p, weights(1, 1), AltitudeConfig{});
  ModifiedSdre modified(p, weights(1, 1), AltitudeConfig{});
  const SampledLoopCheck c = check(classic, 1000);
  const SampledLoopCheck m = check(modified, 1000);
  // A: four double integrators [z, phi, theta, psi]; B: 1/m on zddot, l/I on the angles.
  Eigen::Matrix<double, 8, 8> a = Eigen::Matrix<double, 8, 8>::Zero();
  for (int i = 0; i < 8; i += 2) a(i, i + 1) = 1.0;
  EXPECT_LT((c.a - a).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_NEAR(c.b(1, 0), 1.0 / p.m, 1e-6);
  EXPECT_NEAR(c.b(3, 1), p.l / p.ix, 1e-6);
  EXPECT_NEAR(c.b(5, 2), p.l / p.iy, 1e-6);
  EXPECT_NEAR(c.b(7, 3), p.l / p.iz, 1e-6);
  // K: the attitude block is R^-1 B' K1 of the ARE of A1 (both laws), u1 from the altitude LQR.
  const Eigen::Matrix<double, 3, 6> k1 =
      weights(1, 1).r.inverse() * modified.sdc().b().transpose() * modified.k1();
  EXPECT_LT(((c.k.bottomRightCorner<3, 6>() - k1).cwiseAbs().maxCoeff()), 1e-6);
  EXPECT_LT((m.k - c.k).cwiseAbs().maxCoeff(), 1e-6);
  const AltitudeChannel altitude(p, AltitudeConfig{});
  EXPECT_NEAR(c.k(0, 0), p.m * altitude.gain()(0), 1e-6);
  EXPECT_NEAR(c.k(0, 1), p.m * altitude.gain()(1), 1e-6);
  EXPECT_LT((c.k.topRightCorner<1, 6>().cwiseAbs().maxCoeff()), 1e-6);  // u1 ignores attitude
  EXPECT_NEAR(c.rho_no_delay, m.rho_no_delay, 1e-9);
  EXPECT_NEAR(c.rho_one_delay, m.rho_one_delay, 1e-9);
}

// The three weight sets of eq. (81) at the default 1 kHz, with both laws: accepted, and the
// sampled loop keeps almost all of the continuous decay rate (numbers in
// docs/model_and_control.md).
TEST(SampledLoop, AcceptsThePapersWeightSetsAtTheDefaultRate) {
  const double sets[3][2] = {{1, 100}, {1, 1}, {100, 1}};
  for (const auto& qr : sets) {
    SCOPED_TRACE(std::to_string(qr[0]) + " / " + std::to_string(qr[1]));
    ClassicSdre classic(model::QuadrotorParams{}, weights(qr[0], qr[1]), AltitudeConfig{});
    ModifiedSdre modified(model::QuadrotorParams{}, weights(qr[0], qr[1]), AltitudeConfig{});
    for (Controller* law : {static_cast<Controller*>(&classic), static_cast<Controller*>(&modified)}) {
      const SampledLoopCheck c = check(*law, 1000);
      EXPECT_TRUE(c.accepted) << c.reason;
      EXPECT_TRUE(c.reason.empty());
      EXPECT_LT(c.rho_one_delay, 1.0);
      EXPECT_GT(c.sampled_decay_per_s, 0.9 * c.continuous_decay_per_s);
      std::printf("q=%g r=%g %s: sigma_c=%.6g 1/s rho0=%.9f rho1=%.9f limit=%.9f sigma_d=%.6g\n",
                  qr[0], qr[1], law->name(), c.continuous_decay_per_s, c.rho_no_delay,
                  c.rho_one_delay, c.rho_limit, c.sampled_decay_per_s);
    }
  }
}

TEST(SampledLoop, RejectsQ1e6R1e3At1kHzSayingWhy) {
  const SampledLoopCheck c = checkClassic(1e6, 1e-3, 1000);
  std::printf("q=1e6 r=1e-3 classic: sigma_c=%.6g rho0=%.6g rho1=%.6g limit=%.9f\n",
              c.continuous_decay_per_s, c.rho_no_delay, c.rho_one_delay, c.rho_limit);
  EXPECT_FALSE(c.accepted);
  EXPECT_GT(c.rho_one_delay, 1.0);
  EXPECT_LT(c.sampled_decay_per_s, 0.0);
  EXPECT_THAT(c.reason, HasSubstr("at 1000 Hz (T = 0.001 s, zero-order hold, up to one period "
                                  "of delay) the sampled loop is unstable: spectral radius "));
  EXPECT_THAT(c.reason, HasSubstr("lower q or raise r, or raise loop.rate_hz"));
  ModifiedSdre modified(model::QuadrotorParams{}, weights(1e6, 1e-3), AltitudeConfig{});
  EXPECT_FALSE(check(modified, 1000).accepted);
  try {
    requireLawFlies(modified, model::QuadrotorParams{}, LawAcceptance{});
    FAIL() << "accepted";
  } catch (const LawCheckError& e) {
    EXPECT_THAT(e.what(), HasSubstr("modified law: at 1000 Hz"));
  }
}

TEST(SampledLoop, ALoopUnstableAtALowRateIsStableAtAHighOne) {
  const SampledLoopCheck slow = checkClassic(100, 1, 5);
  const SampledLoopCheck fast = checkClassic(100, 1, 1000);
  EXPECT_FALSE(slow.accepted);
  EXPECT_GT(slow.rho_one_delay, 1.0);
  EXPECT_THAT(slow.reason, HasSubstr("at 5 Hz"));
  EXPECT_TRUE(fast.accepted) << fast.reason;
  // The continuous design is the same at every rate.
  EXPECT_NEAR(slow.continuous_decay_per_s, fast.continuous_decay_per_s, 1e-9);
}

TEST(SampledLoop, OnceAcceptedARateStaysAcceptedAboveAndTendsToTheContinuousLoop) {
  bool accepted = false;
  for (double rate = 50.0; rate <= 10000.0; rate *= 1.25) {
    SCOPED_TRACE(rate);
    const SampledLoopCheck c = checkClassic(100, 1, rate);
    if (accepted) {
      EXPECT_TRUE(c.accepted) << c.reason;
    }
    accepted = c.accepted;
  }
  EXPECT_TRUE(accepted);
  // While unstable, the per-period growth falls as the rate rises.
  double previous = 1e300;
  for (const double rate : {10.0, 50.0, 100.0, 200.0, 300.0}) {
    const SampledLoopCheck c = checkClassic(100, 1, rate);
    EXPECT_GT(c.rho_one_delay, 1.0) << rate;
    EXPECT_LT(c.rho_one_delay, previous) << rate;
    previous = c.rho_one_delay;
  }
  // Fast sampling keeps the continuous design's decay rate.
  const SampledLoopCheck fast = checkClassic(100, 1, 10000);
  EXPECT_NEAR(fast.sampled_decay_per_s, fast.continuous_decay_per_s,
              0.01 * fast.continuous_decay_per_s);
}

/// The lowest rate [Hz] at which q = 100, r = 1 is accepted with margin `fraction` (bisection).
double lowestAcceptedRate(double fraction) {
  double lo = 100.0, hi = 1000.0;  // rejected at 100 Hz, accepted at 1 kHz
  EXPECT_FALSE(checkClassic(100, 1, lo, fraction).accepted);
  EXPECT_TRUE(checkClassic(100, 1, hi, fraction).accepted);
  for (int i = 0; i < 40; ++i) {
    const double mid = 0.5 * (lo + hi);
    (checkClassic(100, 1, mid, fraction).accepted ? hi : lo) = mid;
  }
  return hi;
}

TEST(SampledLoop, AStricterMarginNeedsAHigherRate) {
  const double loose = lowestAcceptedRate(0.1);
  const double strict = lowestAcceptedRate(0.9);
  EXPECT_GT(strict, loose);
  // Same loop, same rate: the limit on the spectral radius tightens with the fraction.
  EXPECT_LT(checkClassic(1, 1, 1000, 0.9).rho_limit, checkClassic(1, 1, 1000, 0.1).rho_limit);
  std::printf("q=100 r=1: lowest accepted rate %.3f Hz (f = 0.1), %.3f Hz (f = 0.9), %.3f Hz "
              "(f = 0.5)\n",
              loose, strict, lowestAcceptedRate(0.5));
}

TEST(SampledLoop, RejectsBadOptions) {
  ClassicSdre law(model::QuadrotorParams{}, weights(1, 1), AltitudeConfig{});
  EXPECT_THROW(check(law, 0.0), std::invalid_argument);
  EXPECT_THROW(check(law, std::nan("")), std::invalid_argument);
  EXPECT_THROW(check(law, 1000, 0.0), std::invalid_argument);
  EXPECT_THROW(check(law, 1000, 1.5), std::invalid_argument);
}

TEST(InitialControl, MustBeWithinThePlantsLimits) {
  ModifiedSdre ok(model::QuadrotorParams{}, weights(1, 1), AltitudeConfig{});
  EXPECT_EQ(checkInitialControl(ok, model::paperInitialState()), "");
  // Rate gains ~ sqrt(q / r) = 3e4 and an initial roll rate of 100 rad/s: |u2| ~ 3e6 > 1e6.
  ModifiedSdre huge(model::QuadrotorParams{}, weights(1e6, 1e-3), AltitudeConfig{});
  model::State spinning = model::paperInitialState();
  spinning(7) = 100.0;
  const std::string why = checkInitialControl(huge, spinning);
  EXPECT_THAT(why, HasSubstr("the control from the initial state has u2 = "));
  EXPECT_THAT(why, HasSubstr("beyond the plant's limit |u_i| <= 1e+06"));
  // From eq. (82) the same law commands less than the limit.
  EXPECT_EQ(checkInitialControl(huge, model::paperInitialState()), "");
  try {
    LawAcceptance a;
    a.rate_hz = 1e7;  // its fastest pole (~1.2e6 rad/s) flies at 10 MHz: only the control fails
    a.x0 = spinning;
    requireLawFlies(huge, model::QuadrotorParams{}, a);
    FAIL() << "accepted";
  } catch (const LawCheckError& e) {
    EXPECT_THAT(e.what(), HasSubstr("modified law: the control from the initial state has u2"));
  }
}

}  // namespace
}  // namespace quad::control
