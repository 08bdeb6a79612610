// Tests of the CARE solver: known solutions (scalar, double integrator, CAREX examples),
// properties on random systems (residual, symmetry, PSD, closed-loop stability), warm starts and
// every refusal.
#include "common/math/care.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace quad::math {
namespace {

using Eigen::MatrixXd;
using ::testing::HasSubstr;

/// The properties every returned solution must have (as in Drake's CARE test helper).
void expectValidSolution(const MatrixXd& a, const MatrixXd& b, const MatrixXd& q, const MatrixXd& r,
                         const CareResult<Eigen::Dynamic, Eigen::Dynamic>& s, double tol = 1e-10) {
  const MatrixXd& x = s.x;
  EXPECT_LE((x - x.transpose()).cwiseAbs().maxCoeff(), 1e-14 * std::max(1.0, x.norm()));
  const MatrixXd res = a.transpose() * x + x * a - x * b * r.inverse() * b.transpose() * x + q;
  EXPECT_LE(res.norm() / std::max(1.0, x.norm() * a.norm() + q.norm()), tol);
  EXPECT_LE(s.relative_residual, tol);
  Eigen::SelfAdjointEigenSolver<MatrixXd> xe(x);
  EXPECT_GE(xe.eigenvalues().minCoeff(), -1e-10 * std::max(1.0, x.norm()));
  const Eigen::EigenSolver<MatrixXd> ce(a - b * s.k, false);
  EXPECT_LT(ce.eigenvalues().real().maxCoeff(), 0.0);
  EXPECT_LE((s.k - r.inverse() * b.transpose() * x).norm(), 1e-12 * std::max(1.0, s.k.norm()));
}

TEST(Care, ScalarMatchesClosedForm) {
  // a x + x a - x b^2/r x + q = 0  =>  x = r (a + sqrt(a^2 + b^2 q / r)) / b^2.
  for (double a : {-3.0, -0.1, 0.0, 0.5, 4.0}) {
    for (double q : {0.01, 1.0, 100.0}) {
      const double b = 2.0, r = 0.5;
      const double expected = r * (a + std::sqrt(a * a + b * b * q / r)) / (b * b);
      const auto s = solveCare(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b),
                               MatrixXd::Constant(1, 1, q), MatrixXd::Constant(1, 1, r));
      EXPECT_NEAR(s.x(0, 0), expected, 1e-12 * expected) << "a=" << a << " q=" << q;
    }
  }
}

TEST(Care, DoubleIntegratorMatchesClosedForm) {
  // A = [0 1; 0 0], B = [0; 1], Q = diag(q1, q2), R = r:
  // x12 = sqrt(q1 r), x22 = sqrt(r (q2 + 2 x12)), x11 = x12 x22 / r.
  for (double q1 : {1e-3, 1.0, 1e4}) {
    for (double r : {1e-2, 1.0, 100.0}) {
      const double q2 = 2.0;
      MatrixXd a(2, 2), b(2, 1), q(2, 2), rr(1, 1);
      a << 0, 1, 0, 0;
      b << 0, 1;
      q << q1, 0, 0, q2;
      rr << r;
      const double x12 = std::sqrt(q1 * r), x22 = std::sqrt(r * (q2 + 2 * x12)),
                   x11 = x12 * x22 / r;
      MatrixXd expected(2, 2);
      expected << x11, x12, x12, x22;
      const auto s = solveCare(a, b, q, rr);
      EXPECT_LE((s.x - expected).norm() / expected.norm(), 1e-12) << "q1=" << q1 << " r=" << r;
      expectValidSolution(a, b, q, rr, s);
    }
  }
}

TEST(Care, CarexExample1_1) {
  // Abels & Benner, CAREX (1999), example 1.1: X = [2 1; 1 2].
  MatrixXd a(2, 2), b(2, 1), q(2, 2), r(1, 1), expected(2, 2);
  a << 0, 1, 0, 0;
  b << 0, 1;
  q << 1, 0, 0, 2;
  r << 1;
  expected << 2, 1, 1, 2;
  const auto s = solveCare(a, b, q, r);
  EXPECT_LE((s.x - expected).norm() / expected.norm(), 1e-14);
}

TEST(Care, CarexExample1_2) {
  // CAREX example 1.2: X = (1 + sqrt(2)) [9 6; 6 4].
  MatrixXd a(2, 2), b(2, 1), q(2, 2), r(1, 1);
  a << 4, 3, -4.5, -3.5;
  b << 1, -1;
  q << 9, 6, 6, 4;
  r << 1;
  const MatrixXd expected = (1 + std::sqrt(2.0)) * q;
  const auto s = solveCare(a, b, q, r);
  EXPECT_LE((s.x - expected).norm() / expected.norm(), 1e-12);
  expectValidSolution(a, b, q, r, s);
}

TEST(Care, FourStateTwoInputAircraftModel) {
  // The A, B of CAREX example 1.3 (Beale & Shafai 1989, L-1011 aircraft) with Q = I, R = I
  // instead of the published, slightly indefinite weight (see carex_test.cc); checked through
  // its properties.
  MatrixXd a(4, 4), b(4, 2);
  a << 0, 1, 0, 0, 0, -1.89, 0.39, -5.53, 0, -0.034, -2.98, 2.43, 0.034, -0.0011, -0.99, -0.21;
  b << 0, 0, 0.36, -1.6, -0.95, -0.032, 0.03, 0;
  const MatrixXd q = MatrixXd::Identity(4, 4);
  const MatrixXd r = MatrixXd::Identity(2, 2);
  const auto s = solveCare(a, b, q, r);
  expectValidSolution(a, b, q, r, s, 1e-13);
}

TEST(Care, CarexExample2_1IllScaledWeights) {
  // CAREX example 2.1 style: weights spanning 12 orders of magnitude; scaling keeps accuracy.
  MatrixXd a(2, 2), b(2, 1), q(2, 2), r(1, 1);
  a << 0, 1, 0, 0;
  b << 0, 1;
  q << 1e6, 0, 0, 1e6;
  r << 1e-6;
  const auto s = solveCare(a, b, q, r);
  const double x12 = std::sqrt(1e6 * 1e-6), x22 = std::sqrt(1e-6 * (1e6 + 2 * x12)),
               x11 = x12 * x22 / 1e-6;
  EXPECT_NEAR(s.x(0, 1), x12, 1e-10 * x12);
  EXPECT_NEAR(s.x(1, 1), x22, 1e-10 * x22);
  EXPECT_NEAR(s.x(0, 0), x11, 1e-10 * x11);
}

TEST(Care, RandomSystemsSatisfyAllSolutionProperties) {
  std::mt19937 rng(12345);
  std::normal_distribution<double> gauss;
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 2 + trial % 7, m = 1 + trial % 3;
    MatrixXd a = MatrixXd::NullaryExpr(n, n, [&] { return gauss(rng); });
    MatrixXd b = MatrixXd::NullaryExpr(n, m, [&] { return gauss(rng); });
    MatrixXd c = MatrixXd::NullaryExpr(n, n, [&] { return gauss(rng); });
    const MatrixXd q = c.transpose() * c + 1e-2 * MatrixXd::Identity(n, n);
    MatrixXd d = MatrixXd::NullaryExpr(m, m, [&] { return gauss(rng); });
    const MatrixXd r = d.transpose() * d + MatrixXd::Identity(m, m);
    const auto s = solveCare(a, b, q, r);
    SCOPED_TRACE("trial " + std::to_string(trial));
    expectValidSolution(a, b, q, r, s);
  }
}

TEST(Care, FixedSizeAndDynamicAgree) {
  Eigen::Matrix<double, 3, 3> a;
  a << 0.1, 1, 0, 0, -0.2, 1, 0.3, 0, 0.5;
  Eigen::Matrix<double, 3, 1> b(0, 0, 1);
  const Eigen::Matrix3d q = Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 1, 1> r;
  r << 2.0;
  const auto fixed = CareSolver<3, 1>().solve(a, b, q, r);
  const auto dyn = solveCare(a, b, q, r);
  EXPECT_LE((fixed.x - dyn.x).norm(), 1e-12 * dyn.x.norm());
}

TEST(Care, WarmStartFromExactSolutionStaysThere) {
  MatrixXd a(2, 2), b(2, 1), q(2, 2), r(1, 1);
  a << 4, 3, -4.5, -3.5;
  b << 1, -1;
  q << 9, 6, 6, 4;
  r << 1;
  const CareSolver<Eigen::Dynamic, Eigen::Dynamic> solver;
  const auto cold = solver.solve(a, b, q, r);
  const auto warm = solver.solveFrom(a, b, q, r, cold.x);
  EXPECT_TRUE(warm.warm_started);
  EXPECT_EQ(warm.sign_iterations, 0);
  EXPECT_LE((warm.x - cold.x).norm(), 1e-12 * cold.x.norm());
}

TEST(Care, WarmStartTracksANearbyEquationInFewNewtonSteps) {
  MatrixXd a(2, 2), b(2, 1), q = MatrixXd::Identity(2, 2), r = MatrixXd::Identity(1, 1);
  a << 0, 1, 0.0, 0;
  b << 0, 1;
  const CareSolver<Eigen::Dynamic, Eigen::Dynamic> solver;
  const auto before = solver.solve(a, b, q, r);
  a(1, 0) = 0.05;  // a nearby equation
  const auto warm = solver.solveFrom(a, b, q, r, before.x);
  const auto cold = solver.solve(a, b, q, r);
  EXPECT_TRUE(warm.warm_started);
  EXPECT_LE(warm.newton_iterations, 4);
  EXPECT_LE((warm.x - cold.x).norm(), 1e-9 * cold.x.norm());
}

TEST(Care, WarmStartFromNonStabilizingGuessFallsBackToColdSolve) {
  // A is unstable, so X0 = 0 (K = 0) is not stabilizing; Newton-Kleinman from it may converge
  // to a non-stabilizing solution, which the checks must catch.
  MatrixXd a(2, 2), b(2, 1), q = MatrixXd::Identity(2, 2), r = MatrixXd::Identity(1, 1);
  a << 1, 1, 0, 2;
  b << 0, 1;
  const CareSolver<Eigen::Dynamic, Eigen::Dynamic> solver;
  const auto s = solver.solveFrom(a, b, q, r, MatrixXd::Zero(2, 2));
  const auto cold = solver.solve(a, b, q, r);
  EXPECT_LE((s.x - cold.x).norm(), 1e-9 * cold.x.norm());
  expectValidSolution(a, b, q, r, s);
}

RiccatiErrorKind errorKindOf(const MatrixXd& a, const MatrixXd& b, const MatrixXd& q,
                             const MatrixXd& r, std::string* message = nullptr) {
  try {
    solveCare(a, b, q, r);
  } catch (const RiccatiError& e) {
    if (message != nullptr) *message = e.what();
    return e.kind();
  }
  ADD_FAILURE() << "expected a RiccatiError";
  return RiccatiErrorKind::kInaccurate;
}

TEST(Care, ThrowsOnShapeMismatch) {
  std::string msg;
  EXPECT_EQ(errorKindOf(MatrixXd::Identity(2, 2), MatrixXd::Ones(3, 1), MatrixXd::Identity(2, 2),
                        MatrixXd::Identity(1, 1), &msg),
            RiccatiErrorKind::kShape);
  EXPECT_THAT(msg, HasSubstr("B 3x1"));
}

TEST(Care, ThrowsOnNonFiniteInput) {
  MatrixXd a = MatrixXd::Identity(2, 2);
  a(0, 1) = std::nan("");
  EXPECT_EQ(
      errorKindOf(a, MatrixXd::Ones(2, 1), MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1)),
      RiccatiErrorKind::kNonFinite);
}

TEST(Care, ThrowsWhenRIsNotPositiveDefinite) {
  const MatrixXd a = MatrixXd::Zero(1, 1), b = MatrixXd::Ones(1, 1), q = MatrixXd::Ones(1, 1);
  EXPECT_EQ(errorKindOf(a, b, q, -MatrixXd::Ones(1, 1)), RiccatiErrorKind::kRNotPositiveDefinite);
  EXPECT_EQ(errorKindOf(a, b, q, MatrixXd::Zero(1, 1)), RiccatiErrorKind::kRNotPositiveDefinite);
  MatrixXd r(2, 2);
  r << 1, 2, 0, 1;  // not symmetric
  EXPECT_EQ(errorKindOf(a, MatrixXd::Ones(1, 2), q, r), RiccatiErrorKind::kRNotPositiveDefinite);
}

TEST(Care, ThrowsWhenQIsNotSymmetric) {
  MatrixXd q(2, 2);
  q << 1, 1e-3, 0, 1;
  std::string msg;
  EXPECT_EQ(errorKindOf(MatrixXd::Zero(2, 2), MatrixXd::Identity(2, 2), q,
                        MatrixXd::Identity(2, 2), &msg),
            RiccatiErrorKind::kQNotSymmetric);
  EXPECT_THAT(msg, HasSubstr("Q is not symmetric"));
}

TEST(Care, SolvesAnIndefiniteQWhenTheStabilizingSolutionExists) {
  // A = -2 I, B = R = I, Q = diag(1, -1): two scalar equations -4x - x^2 + q = 0 with the
  // stabilizing roots x = -2 + sqrt(4 + q): -2 + sqrt(5) for q = 1, -2 + sqrt(3) (negative) for
  // q = -1.
  MatrixXd a = -2.0 * MatrixXd::Identity(2, 2), q(2, 2);
  q << 1, 0, 0, -1;
  const auto s = solveCare(a, MatrixXd::Identity(2, 2), q, MatrixXd::Identity(2, 2));
  EXPECT_NEAR(s.x(0, 0), -2.0 + std::sqrt(5.0), 1e-14);
  EXPECT_NEAR(s.x(1, 1), -2.0 + std::sqrt(3.0), 1e-14);
  EXPECT_NEAR(s.x(0, 1), 0.0, 1e-14);
  EXPECT_LT(s.closed_loop_abscissa, 0.0);
}

TEST(Care, ThrowsImaginaryAxisForAnIndefiniteQWithoutStabilizingSolution) {
  // A = 0, B = 1, Q = -1, R = 1: x^2 = -1 has no real solution; the Hamiltonian
  // [0 -1; 1 0] has the eigenvalues +-i.
  std::string msg;
  EXPECT_EQ(errorKindOf(MatrixXd::Zero(1, 1), MatrixXd::Ones(1, 1), -MatrixXd::Ones(1, 1),
                        MatrixXd::Ones(1, 1), &msg),
            RiccatiErrorKind::kImaginaryAxisEigenvalues);
  EXPECT_THAT(msg, HasSubstr("imaginary axis"));
}

TEST(Care, SolvesRankDeficientQThatIsSemidefiniteOnlyToRounding) {
  // Q = c c' / 3 with c = (1, 0.1, 3): rank one and PSD, but in floating point its smallest
  // eigenvalue is negative at rounding level; Q is accepted and solved.
  Eigen::Vector3d c(1.0, 0.1, 3.0);
  const MatrixXd q = c * c.transpose() * (1.0 / 3.0);
  const double q_min = Eigen::SelfAdjointEigenSolver<MatrixXd>(q).eigenvalues().minCoeff();
  EXPECT_LT(q_min, 0.0);
  EXPECT_GT(q_min, -1e-14);
  MatrixXd a(3, 3);
  a << 0, 1, 0, 0, 0, 1, 1, -2, 0.5;
  const MatrixXd b = Eigen::Vector3d(0, 0, 1);
  const auto s = solveCare(a, b, q, MatrixXd::Identity(1, 1));
  expectValidSolution(a, b, q, MatrixXd::Identity(1, 1), s);
}

TEST(Care, ThrowsWhenPairIsNotStabilizable) {
  MatrixXd a(2, 2), b(2, 1);
  a << 1, 0, 0, -1;  // the unstable mode 1 is not reached by B
  b << 0, 1;
  std::string msg;
  EXPECT_EQ(errorKindOf(a, b, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1), &msg),
            RiccatiErrorKind::kNotStabilizable);
  EXPECT_THAT(msg, HasSubstr("mode lambda = 1 + 0i"));
}

TEST(Care, SolvesWhenAnUnobservableModeIsUnstable) {
  // A = 1, B = 1, Q = 0, R = 1: (Q, A) is not detectable, but the Hamiltonian's eigenvalues are
  // +-1, so the stabilizing solution exists: 2x - x^2 = 0, x = 2 (closed loop -1). (x = 0, the
  // PSD minimal solution, is not stabilizing.)
  const auto s = solveCare(MatrixXd::Ones(1, 1), MatrixXd::Ones(1, 1), MatrixXd::Zero(1, 1),
                           MatrixXd::Ones(1, 1));
  EXPECT_NEAR(s.x(0, 0), 2.0, 1e-14);
  EXPECT_NEAR(s.closed_loop_abscissa, -1.0, 1e-14);
}

TEST(Care, ThrowsNotDetectableForAnUnobservableModeOnTheImaginaryAxis) {
  // Undamped oscillator with Q = 0: its modes +-i are unobservable (the Hamiltonian's
  // eigenvalues are +-i); the precondition check names the cause.
  MatrixXd a(2, 2), b(2, 1);
  a << 0, 1, -1, 0;
  b << 0, 1;
  EXPECT_EQ(errorKindOf(a, b, MatrixXd::Zero(2, 2), MatrixXd::Identity(1, 1)),
            RiccatiErrorKind::kNotDetectable);
  EXPECT_EQ(errorKindOf(MatrixXd::Zero(1, 1), MatrixXd::Ones(1, 1), MatrixXd::Zero(1, 1),
                        MatrixXd::Ones(1, 1)),
            RiccatiErrorKind::kNotDetectable);
}

TEST(Care, SolvesTheOscillatorWithTinyButPositiveWeight) {
  // Q = 1e-30 I: detectable, closed-loop poles 7e-16 left of the axis; still solved.
  MatrixXd a(2, 2), b(2, 1);
  a << 0, 1, -1, 0;
  b << 0, 1;
  const MatrixXd q = 1e-30 * MatrixXd::Identity(2, 2), r = MatrixXd::Identity(1, 1);
  const auto s = solveCare(a, b, q, r);
  EXPECT_LT(s.closed_loop_abscissa, 0.0);
  EXPECT_LE(s.relative_residual, 1e-10);
}

TEST(Care, ThrowsWhenHamiltonianEigenvaluesAreNumericallyOnTheImaginaryAxis) {
  // Q = 1e-40 I: (Q, A) is detectable in exact arithmetic, but the Hamiltonian's eigenvalues
  // are 7e-21 off the axis, below working precision relative to ||H||.
  MatrixXd a(2, 2), b(2, 1);
  a << 0, 1, -1, 0;
  b << 0, 1;
  std::string msg;
  EXPECT_EQ(errorKindOf(a, b, 1e-40 * MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1), &msg),
            RiccatiErrorKind::kImaginaryAxisEigenvalues);
  EXPECT_THAT(msg, HasSubstr("imaginary axis"));
}

TEST(Care, ThrowsInaccurateWhenTheSolveCompletesButMissesTheResidualTolerance) {
  // GIVEN the double integrator (stabilizable, detectable, Hamiltonian eigenvalues far from the
  // axis) and a residual tolerance of 1e-17, below the ~1e-16 rounding floor of any solution
  // WHEN it is solved cold THEN the sign iteration and the refinement complete, the residual
  // check fails, and the diagnosis finds none of the structural causes: kInaccurate, naming the
  // residual reached and the tolerance.
  MatrixXd a(2, 2), b(2, 1);
  a << 0, 1, 0, 0;
  b << 0, 1;
  CareOptions strict;
  strict.residual_tolerance = 1e-17;
  strict.warm_residual_target = 1e-17;
  const CareSolver<Eigen::Dynamic, Eigen::Dynamic> solver(strict);
  try {
    solver.solve(a, b, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
    FAIL() << "expected RiccatiError";
  } catch (const RiccatiError& e) {
    EXPECT_EQ(e.kind(), RiccatiErrorKind::kInaccurate) << e.what();
    EXPECT_THAT(e.what(), HasSubstr("relative residual"));
    EXPECT_THAT(e.what(), HasSubstr("tolerance 1e-17"));
  }
  // The same problem at the default tolerance is solved (the refusal is the check's, not the
  // problem's).
  EXPECT_LE(solver.options().residual_tolerance, 1e-17);
  EXPECT_NO_THROW(solveCare(a, b, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1)));
}

TEST(Care, WarmStateReusesItsFactorizationAlongASequenceOfNearbyEquations) {
  // GIVEN a sequence of nearby equations A_k = A + k dA (a slowly drifting SDRE)
  // WHEN each is solved warm from the previous solution with one WarmState kept across them
  // THEN every result has a residual within warm_residual_target, equals the cold solve, and
  // after the first factorization most steps reuse it (chord corrections, no new factorization).
  Eigen::Matrix<double, 4, 4> a;
  a << 0, 1, 0, 0, 0, 0, 0.3, 0, 0, 0, 0, 1, 0.2, 0, 0, 0;
  Eigen::Matrix<double, 4, 2> b;
  b << 0, 0, 1, 0, 0, 0, 0, 1;
  Eigen::Matrix<double, 4, 4> da = Eigen::Matrix<double, 4, 4>::Zero();
  da(1, 2) = 1e-3;
  da(3, 0) = -1e-3;
  const Eigen::Matrix<double, 4, 4> q = 10.0 * Eigen::Matrix<double, 4, 4>::Identity();
  const Eigen::Matrix2d r = Eigen::Matrix2d::Identity();
  const CareSolver<4, 2> solver;
  const auto prepared = solver.prepare(b, q, r);
  CareSolver<4, 2>::WarmState state;
  Eigen::Matrix<double, 4, 4> x = solver.solve(a, prepared).x;
  int factorizations = 0;
  for (int k = 1; k <= 50; ++k) {
    const Eigen::Matrix<double, 4, 4> ak = a + k * da;
    const auto warm = solver.solveFrom(ak, prepared, x, &state);
    const auto cold = solver.solve(ak, prepared);
    ASSERT_TRUE(warm.warm_started) << "step " << k;
    EXPECT_LE(warm.relative_residual, solver.options().warm_residual_target) << "step " << k;
    EXPECT_LT(warm.closed_loop_abscissa, 0.0);
    EXPECT_LE((warm.x - cold.x).norm(), 1e-12 * cold.x.norm()) << "step " << k;
    factorizations += warm.lyapunov_factorizations;
    x = warm.x;
  }
  EXPECT_GE(factorizations, 1);
  EXPECT_LE(factorizations, 10);
}

TEST(Care, AStaleWarmStateChangesTheWorkNotTheAnswer) {
  // GIVEN a WarmState factorized on a far-away equation (A scaled by -5: another closed loop)
  // WHEN it serves a warm solve of the original equation
  // THEN the chord corrections contract too slowly, the operator is refactorized, and the
  // answer equals the cold solve (or the solve falls back to it).
  MatrixXd a(3, 3), b(3, 1);
  a << 0, 1, 0, 0, 0, 1, -1, -2, 0.5;
  b << 0, 0, 1;
  const MatrixXd q = MatrixXd::Identity(3, 3), r = MatrixXd::Identity(1, 1);
  const CareSolver<Eigen::Dynamic, Eigen::Dynamic> solver;
  const auto prepared = solver.prepare(b, q, r);
  CareSolver<Eigen::Dynamic, Eigen::Dynamic>::WarmState state;
  const MatrixXd far = -5.0 * a;
  const auto first = solver.solveFrom(far, prepared, solver.solve(far, prepared).x * 1.01, &state);
  ASSERT_TRUE(first.warm_started);
  const auto cold = solver.solve(a, prepared);
  const auto warm = solver.solveFrom(a, prepared, cold.x * 1.05, &state);
  EXPECT_LE((warm.x - cold.x).norm(), 1e-10 * cold.x.norm());
  EXPECT_LE(warm.relative_residual, solver.options().residual_tolerance);
  if (warm.warm_started) {
    EXPECT_GE(warm.lyapunov_factorizations, 1);
  }
}

TEST(Care, SolvesAStiffProblemWithHamiltonianEigenvaluesSevenOrdersApart) {
  // A = diag(-1e-6, -1e7), B = Q = I, R = 1e12 I: Hamiltonian eigenvalues +-1.4e-6 and +-1e7.
  // Two scalar equations 2 a x - x^2 / 1e12 + 1 = 0 with x = 1 / (sqrt(a^2 + 1e-12) - a).
  MatrixXd stiff(2, 2);
  stiff << -1e-6, 0, 0, -1e7;
  const MatrixXd r = 1e12 * MatrixXd::Identity(2, 2);
  const auto s = solveCare(stiff, MatrixXd::Identity(2, 2), MatrixXd::Identity(2, 2), r);
  for (int i = 0; i < 2; ++i) {
    const double a = stiff(i, i);
    const double exact = 1.0 / (std::sqrt(a * a + 1e-12) - a);
    EXPECT_NEAR(s.x(i, i), exact, 1e-12 * exact);
  }
  EXPECT_LT(s.closed_loop_abscissa, 0.0);
}

TEST(Care, SmallWeightsAreJudgedRelativeToTheirScale) {
  // Q = diag(1, 1e-10) on an unstable A is detectable (x22 = 4 + O(1e-10)).
  MatrixXd a(2, 2), q(2, 2);
  a << 1, 0, 0, 2;
  q << 1, 0, 0, 1e-10;
  const auto s = solveCare(a, MatrixXd::Identity(2, 2), q, MatrixXd::Identity(2, 2));
  EXPECT_NEAR(s.x(1, 1), 4.0, 1e-8);
  // R = 1e-18 is as positive definite as R = 1: B R^-1 B' is that of B = 1e9, R = 1.
  const MatrixXd one = MatrixXd::Ones(1, 1);
  const auto tiny_r = solveCare(one, one, one, 1e-18 * one);
  const auto big_b = solveCare(one, 1e9 * one, one, one);
  EXPECT_NEAR(tiny_r.x(0, 0), big_b.x(0, 0), 1e-12 * big_b.x(0, 0));
  EXPECT_NEAR(tiny_r.x(0, 0), 1e-18 * (1 + std::sqrt(1 + 1e18)), 1e-12 * tiny_r.x(0, 0));
}

TEST(Care, WarmStartRejectsAWronglyShapedGuess) {
  const CareSolver<Eigen::Dynamic, Eigen::Dynamic> solver;
  const MatrixXd one = MatrixXd::Ones(1, 1);
  EXPECT_THROW(solver.solveFrom(one, one, one, one, MatrixXd::Zero(2, 2)), RiccatiError);
}

TEST(CareOptions, RejectsOutOfRangeOptions) {
  CareOptions bad;
  bad.max_sign_iterations = 0;
  EXPECT_THROW((CareSolver<2, 1>{bad}), std::invalid_argument);
  bad = CareOptions{};
  bad.residual_tolerance = 0.0;
  EXPECT_THROW((CareSolver<2, 1>{bad}), std::invalid_argument);
  bad = CareOptions{};
  bad.warm_residual_target = 2.0 * bad.residual_tolerance;  // above the tolerance
  EXPECT_THROW((CareSolver<2, 1>{bad}), std::invalid_argument);
}

TEST(Pbh, DetectsStabilizabilityAndDetectability) {
  MatrixXd a(2, 2), b(2, 1), q(2, 2);
  a << -1, 0, 0, 2;
  b << 0, 1;
  EXPECT_TRUE(isStabilizable(a, b));  // the uncontrollable mode -1 is stable
  b << 1, 0;
  std::complex<double> mode;
  EXPECT_FALSE(isStabilizable(a, b, &mode));
  EXPECT_DOUBLE_EQ(mode.real(), 2.0);
  q << 1, 0, 0, 0;
  EXPECT_FALSE(isDetectable(q, a));
  q << 0, 0, 0, 1;
  EXPECT_TRUE(isDetectable(q, a));
}

}  // namespace
}  // namespace quad::math
