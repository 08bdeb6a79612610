// Controller tests: closed-loop convergence of both laws from the paper's x0 for the three
// weight sets of eq. (81), agreement between them, the properties the paper's derivation relies
// on (exact cancellation of A2, linear closed loop, Lyapunov decrease), the stability report
// and the refusals.
#include "common/control/sdre.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <memory>
#include <random>

#include "common/sim/closed_loop.h"

namespace quad::control {
namespace {

using model::State;

struct WeightCase {
  const char* name;
  double q, r;
};
const WeightCase kPaperWeights[] = {{"q1_r100", 1, 100}, {"q1_r1", 1, 1}, {"q100_r1", 100, 1}};

SdreWeights makeWeights(const WeightCase& c) {
  SdreWeights w;
  w.q *= c.q;
  w.r *= c.r;
  return w;
}

std::unique_ptr<Controller> make(ControllerKind kind, const SdreWeights& w,
                                 const AltitudeConfig& alt = {}) {
  const model::QuadrotorParams p;
  if (kind == ControllerKind::kClassic) return std::make_unique<ClassicSdre>(p, w, alt);
  return std::make_unique<ModifiedSdre>(p, w, alt);
}

class PaperExperiment : public ::testing::TestWithParam<WeightCase> {};

TEST_P(PaperExperiment, BothLawsStabilizeTheAttitudeFromX0AndAgree) {
  // GIVEN the paper's x0 (eq. (82)), the ideal actuator and a weight set of eq. (81)
  // WHEN each law flies 5 s at dt = 1 ms
  // THEN the attitude converges to zero and the two laws' trajectories stay close.
  const model::Quadrotor plant(model::QuadrotorParams{}, model::ActuatorModel::kIdeal);
  const SdreWeights w = makeWeights(GetParam());
  const State x0 = model::paperInitialState();
  sim::Trajectory runs[2];
  int i = 0;
  for (ControllerKind kind : {ControllerKind::kClassic, ControllerKind::kModified}) {
    auto c = make(kind, w);
    runs[i] = sim::simulate(plant, *c, x0, 1e-3, 5000);
    const sim::RunMetrics m = sim::computeMetrics(runs[i], w);
    SCOPED_TRACE(c->name());
    for (const auto& x : runs[i].x) ASSERT_TRUE(x.allFinite());
    EXPECT_LT(m.final_attitude_norm, 0.02 * x0.segment<6>(6).norm());
    EXPECT_LT(m.settling_time_s, 5.0);
    EXPECT_GT(m.cost, 0.0);
    ++i;
  }
  // The paper: "the waveforms for both methods are convergent", differences small. Here the
  // difference stays below 3 % of the largest initial angle.
  EXPECT_LT(sim::maxAttitudeDifference(runs[0], runs[1]),
            0.03 * x0.segment<6>(6).cwiseAbs().maxCoeff());
  // Both end close to each other (and to zero).
  EXPECT_LT((runs[0].x.back() - runs[1].x.back()).segment<6>(6).norm(), 0.01);
}

std::string weightCaseName(const ::testing::TestParamInfo<WeightCase>& param_info) {
  return param_info.param.name;
}
INSTANTIATE_TEST_SUITE_P(Eq81, PaperExperiment, ::testing::ValuesIn(kPaperWeights), weightCaseName);

TEST(ClassicSdre, EveryStepSolvesTheStateDependentRiccatiEquation) {
  const model::Quadrotor plant(model::QuadrotorParams{}, model::ActuatorModel::kIdeal);
  const SdreWeights w = makeWeights(kPaperWeights[2]);
  ClassicSdre c(model::QuadrotorParams{}, w, {});
  State x = model::paperInitialState();
  int warm = 0;
  for (int k = 0; k < 1500; ++k) {
    const ControlOutput out = c.compute(x);
    ASSERT_LE(out.diagnostics.riccati_residual, 1e-10) << "step " << k;
    ASSERT_TRUE(out.u.allFinite());
    warm += out.diagnostics.warm_started ? 1 : 0;
    x = plant.step(x, plant.actuate(out.u), 1e-3);
  }
  EXPECT_GT(warm, 1400);  // the warm start carries nearly every step
}

TEST(ClassicSdre, WarmStartedControlEqualsAColdSolveAtTheSameState) {
  const model::Quadrotor plant(model::QuadrotorParams{}, model::ActuatorModel::kIdeal);
  const SdreWeights w = makeWeights(kPaperWeights[1]);
  ClassicSdre running(model::QuadrotorParams{}, w, {});
  State x = model::paperInitialState();
  for (int k = 0; k < 300; ++k) x = plant.step(x, plant.actuate(running.compute(x).u), 1e-3);
  const ControlOutput warm = running.compute(x);
  ClassicSdre fresh(model::QuadrotorParams{}, w, {});
  const ControlOutput cold = fresh.compute(x);
  EXPECT_TRUE(warm.diagnostics.warm_started);
  EXPECT_FALSE(cold.diagnostics.warm_started);
  EXPECT_LE((warm.u - cold.u).norm(), 1e-8 * (1.0 + cold.u.norm()));
}

/// The classic law with its warm start disabled: every step a cold solve.
class ColdEveryStep final : public Controller {
 public:
  explicit ColdEveryStep(const SdreWeights& w) : law_(model::QuadrotorParams{}, w, {}) {}
  ControllerKind kind() const override { return ControllerKind::kClassic; }

 private:
  void computeLaw(const State& x, ControlOutput* out) override {
    law_.reset();
    *out = law_.compute(x);
  }
  ClassicSdre law_;
};

TEST_P(PaperExperiment, WarmStartedFlightEqualsTheFlightWithAColdSolveEveryStep) {
  // GIVEN the paper's 5 s flight from x0 WHEN it is flown by the classic law (warm starts, kept
  // Lyapunov factorization, corrections to warm_residual_target) and by the same law solving
  // every step cold THEN the trajectories agree to 1e-10: the warm start's stopping rule does not
  // move the flight (stopping at the 1e-10 residual tolerance instead moves it by ~1e-8).
  const model::Quadrotor plant(model::QuadrotorParams{}, model::ActuatorModel::kIdeal);
  const SdreWeights w = makeWeights(GetParam());
  ClassicSdre warm(model::QuadrotorParams{}, w, {});
  ColdEveryStep cold(w);
  const sim::Trajectory a = sim::simulate(plant, warm, model::paperInitialState(), 1e-3, 5000);
  const sim::Trajectory b = sim::simulate(plant, cold, model::paperInitialState(), 1e-3, 5000);
  ASSERT_EQ(a.x.size(), b.x.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < a.x.size(); ++k) {
    worst = std::max(worst, (a.x[k] - b.x[k]).cwiseAbs().maxCoeff());
  }
  EXPECT_LE(worst, 1e-10);
  EXPECT_EQ(a.cold_solves, 1);
  EXPECT_EQ(b.cold_solves, static_cast<int>(b.x.size()));
}

TEST(ClassicSdre, SystemIsControllableAlongTheFlight) {
  // Eq. (23): W(x) has full rank (B actuates every acceleration row).
  ClassicSdre c(model::QuadrotorParams{}, SdreWeights{}, {});
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-5, 5);
  for (int trial = 0; trial < 20; ++trial) {
    State x = model::paperInitialState();
    for (int i = 6; i < 12; ++i) x(i) = u(rng);
    const ControllabilityReport r = c.controllabilityAt(x);
    EXPECT_TRUE(r.controllable());
    EXPECT_GT(r.sigma_min, 1e-6 * r.sigma_max);  // far from rank loss
  }
}

TEST(Controllability, ReportsRankLossOfAnUnactuatedAxis) {
  // Remove the yaw input: psi is then uncontrollable and W(x) of eq. (23) has rank 4.
  model::AttitudeSdc sdc(model::QuadrotorParams{});
  model::AttitudeInputMatrix b = sdc.b();
  b.col(2).setZero();
  const ControllabilityReport r = controllability(sdc.a(model::AttitudeState::Zero()), b);
  EXPECT_EQ(r.rank, 4);
  EXPECT_FALSE(r.controllable());
  EXPECT_TRUE(controllability(sdc.a(model::AttitudeState::Zero()), sdc.b()).controllable());
}

TEST(ModifiedSdre, PseudoinverseCancelsTheMatchedNonlinearityExactly) {
  const model::QuadrotorParams p;
  ModifiedSdre c(p, makeWeights(kPaperWeights[0]), {});
  const model::AttitudeSdc sdc(p);
  const model::AttitudeMatrix s =
      sdc.b() * (100.0 * Eigen::Matrix3d::Identity()).inverse() * sdc.b().transpose();
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-5, 5);
  for (int trial = 0; trial < 20; ++trial) {
    State x = State::Zero();
    for (int i = 0; i < 12; ++i) x(i) = u(rng);
    const model::AttitudeMatrix a2 = sdc.a2(model::AttitudeSdc::attitude(x));
    // Eq. (35): A2(x) - B R^-1 B' K2(x) = 0.
    EXPECT_LE((a2 - s * c.k2(x)).norm(), 1e-12 * (1.0 + a2.norm()));
    EXPECT_LE(c.cancellationResidual(x), 1e-12 * (1.0 + a2.norm()));
    // The per-step diagnostic (from a constant Gram matrix) agrees with the matrix form.
    const double per_step = c.compute(x).diagnostics.cancellation_residual;
    EXPECT_TRUE(std::isfinite(per_step));
    EXPECT_LE(std::abs(per_step - c.cancellationResidual(x)), 1e-12 * (1.0 + a2.norm()));
  }
}

TEST(ModifiedSdre, ClosedLoopIsTheLinearSystemOfA1MinusSK1) {
  // With A2 cancelled, eq. (56) reduces to dx_I/dt = (A1 - B R^-1 B' K1) x_I at every state.
  const model::QuadrotorParams p;
  const model::Quadrotor plant(p, model::ActuatorModel::kIdeal);
  const SdreWeights w = makeWeights(kPaperWeights[1]);
  ModifiedSdre c(p, w, {});
  const model::AttitudeSdc& sdc = c.sdc();
  const model::AttitudeMatrix acl =
      sdc.a1() - sdc.b() * w.r.inverse() * sdc.b().transpose() * c.k1();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-3, 3);
  for (int trial = 0; trial < 20; ++trial) {
    State x = State::Zero();
    for (int i = 6; i < 12; ++i) x(i) = u(rng);
    const State f = plant.derivative(x, c.compute(x).u, 0.0);
    const model::AttitudeState xi = model::AttitudeSdc::attitude(x);
    EXPECT_LE((f.segment<6>(6) - acl * xi).norm(), 1e-10 * (1.0 + xi.norm()));
  }
}

TEST(ModifiedSdre, LyapunovFunctionDecreasesAtEveryStep) {
  // Section 4: V = x_I' K1 x_I with dV/dt = -x_I'(K1 S K1 + Q) x_I <= -k3 |x_I|^2.
  const model::QuadrotorParams p;
  const model::Quadrotor plant(p, model::ActuatorModel::kIdeal);
  for (const WeightCase& wc : kPaperWeights) {
    ModifiedSdre c(p, makeWeights(wc), {});
    State x = model::paperInitialState();
    double v_prev = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 5000; ++k) {
      const model::AttitudeState xi = model::AttitudeSdc::attitude(x);
      const double v = xi.dot(c.k1() * xi);
      ASSERT_LT(v, v_prev) << wc.name << " step " << k;
      v_prev = v;
      x = plant.step(x, plant.actuate(c.compute(x).u), 1e-3);
    }
  }
}

TEST(ModifiedSdre, StabilityReportHasTheConstantsOfSectionFour) {
  for (const WeightCase& wc : kPaperWeights) {
    const SdreWeights w = makeWeights(wc);
    ModifiedSdre c(model::QuadrotorParams{}, w, {});
    const ModifiedSdreReport& r = c.report();
    EXPECT_LT(r.closed_loop_eigenvalues.real().maxCoeff(), 0.0) << wc.name;
    // Independent recomputation of eqs. (59), (60), (65) and of eig(A1 - S K1).
    const model::AttitudeSdc& sdc = c.sdc();
    const model::AttitudeMatrix s = sdc.b() * w.r.inverse() * sdc.b().transpose();
    const Eigen::SelfAdjointEigenSolver<model::AttitudeMatrix> k1_eig(c.k1());
    const Eigen::SelfAdjointEigenSolver<model::AttitudeMatrix> decay_eig(c.k1() * s * c.k1() + w.q);
    EXPECT_NEAR(r.k1, k1_eig.eigenvalues().minCoeff(), 1e-12 * r.k2);
    EXPECT_NEAR(r.k2, k1_eig.eigenvalues().maxCoeff(), 1e-12 * r.k2);
    EXPECT_NEAR(r.k3, decay_eig.eigenvalues().minCoeff(),
                1e-10 * decay_eig.eigenvalues().maxCoeff());
    EXPECT_GT(r.k1, 0.0);  // K1 positive definite: V = x' K1 x is a Lyapunov function
    const Eigen::EigenSolver<model::AttitudeMatrix> cl(sdc.a1() - s * c.k1(), false);
    EXPECT_NEAR(cl.eigenvalues().real().maxCoeff(), r.closed_loop_eigenvalues.real().maxCoeff(),
                1e-9);
    // K1 S K1 + Q >= Q, so k3 >= lambda_min(Q) = q.
    EXPECT_GE(r.k3, wc.q * (1.0 - 1e-12));
    EXPECT_LE(r.riccati_residual, 1e-12);
    // k1, k2 bound V = x' K1 x (eq. (58)).
    const model::AttitudeState xi = model::AttitudeState::Ones();
    const double v = xi.dot(c.k1() * xi);
    EXPECT_GE(v, r.k1 * xi.squaredNorm() * (1 - 1e-12));
    EXPECT_LE(v, r.k2 * xi.squaredNorm() * (1 + 1e-12));
  }
}

TEST(Controllers, AttitudeDoesNotDependOnTheAltitudeChannel) {
  // At theta = pi/2 the thrust has no vertical component; the altitude channel saturates and the
  // attitude trajectory must be the same whatever its tuning.
  const model::Quadrotor plant(model::QuadrotorParams{}, model::ActuatorModel::kIdeal);
  AltitudeConfig stiff;
  stiff.q_z = 100.0;
  stiff.max_thrust = 10.0;
  stiff.min_tilt_cos = 0.9;
  for (ControllerKind kind : {ControllerKind::kClassic, ControllerKind::kModified}) {
    auto a = make(kind, SdreWeights{}), b = make(kind, SdreWeights{}, stiff);
    const auto ta = sim::simulate(plant, *a, model::paperInitialState(), 1e-3, 1000);
    const auto tb = sim::simulate(plant, *b, model::paperInitialState(), 1e-3, 1000);
    EXPECT_EQ(sim::maxAttitudeDifference(ta, tb), 0.0);
    for (const auto& u : tb.u) {
      ASSERT_TRUE(std::isfinite(u(0)));
      ASSERT_GE(u(0), 0.0);
      ASSERT_LE(u(0), 10.0);
    }
  }
}

TEST(Controllers, RotorModelSaturatesButStaysFinite) {
  // The paper's initial torques exceed what the rotors give: the run saturates, never NaNs.
  const model::Quadrotor plant(model::QuadrotorParams{}, model::ActuatorModel::kRotor);
  for (ControllerKind kind : {ControllerKind::kClassic, ControllerKind::kModified}) {
    auto c = make(kind, makeWeights(kPaperWeights[2]));
    const auto t = sim::simulate(plant, *c, model::paperInitialState(), 1e-3, 5000);
    EXPECT_GT(t.saturated_steps, 0);
    for (std::size_t k = 0; k < t.x.size(); ++k) {
      ASSERT_TRUE(t.x[k].allFinite()) << k;
      ASSERT_TRUE(t.u_applied[k].allFinite()) << k;
    }
  }
}

TEST(Controllers, RejectNonFiniteStateWithAClearError) {
  for (ControllerKind kind : {ControllerKind::kClassic, ControllerKind::kModified}) {
    auto c = make(kind, SdreWeights{});
    State x = model::paperInitialState();
    x(9) = std::nan("");
    EXPECT_THROW(
        {
          try {
            c->compute(x);
          } catch (const std::invalid_argument& e) {
            EXPECT_THAT(e.what(), ::testing::HasSubstr("NaN"));
            throw;
          }
        },
        std::invalid_argument);
  }
}

TEST(Controllers, ComputeTimedTimesTheSameControlThatComputeReturns) {
  // GIVEN two identical laws WHEN one is stepped with compute() and the other with
  // computeTimed() along the same states THEN the controls are identical, compute() reports no
  // time and computeTimed() a positive one.
  for (ControllerKind kind : {ControllerKind::kClassic, ControllerKind::kModified}) {
    auto plain = make(kind, SdreWeights{});
    auto timed = make(kind, SdreWeights{});
    const model::Quadrotor plant(model::QuadrotorParams{}, model::ActuatorModel::kIdeal);
    State x = model::paperInitialState();
    for (int k = 0; k < 20; ++k) {
      const ControlOutput a = plain->compute(x);
      const ControlOutput b = timed->computeTimed(x);
      ASSERT_EQ(a.u, b.u) << plain->name() << " step " << k;
      EXPECT_EQ(a.diagnostics.solve_time_s, 0.0);
      EXPECT_GT(b.diagnostics.solve_time_s, 0.0);
      x = plant.step(x, plant.actuate(a.u), 1e-3);
    }
  }
}

TEST(Controllers, RejectInvalidWeights) {
  SdreWeights w;
  w.r(1, 1) = 0.0;
  EXPECT_THROW(make(ControllerKind::kClassic, w), std::invalid_argument);
  EXPECT_THROW(make(ControllerKind::kModified, w), std::invalid_argument);
  w = SdreWeights{};
  w.q(2, 2) = -1.0;
  EXPECT_THROW(make(ControllerKind::kModified, w), std::invalid_argument);
  w = SdreWeights{};
  w.q(0, 1) = 0.5;  // not symmetric
  EXPECT_THROW(make(ControllerKind::kClassic, w), std::invalid_argument);
}

TEST(ControllerKind, ParsesKnownNamesAndRejectsOthers) {
  EXPECT_EQ(controllerKindFromString("classic"), ControllerKind::kClassic);
  EXPECT_EQ(controllerKindFromString("modified"), ControllerKind::kModified);
  EXPECT_THROW(controllerKindFromString("lqr"), std::invalid_argument);
}

}  // namespace
}  // namespace quad::control
