// CARE solver on small benchmark examples of the CAREX collection:
//
//   J. Abels, P. Benner, "CAREX - A Collection of Benchmark Examples for Continuous-Time
//   Algebraic Riccati Equations (Version 2.0)", SLICOT Working Note 1999-14, November 1999.
//
// Data read from the collection's reference generator, SLICOT routine BB01AD
// (SLICOT-Reference: src/BB01AD.f, data files benchmark_data/BB0110{3,4,5}.dat), and checked
// against the version-1 MATLAB generator carex.m (Benner, Laub, Mehrmann 1995, examples #3-#5
// and #7-#10 there are 1.3-1.5 and 2.1-2.4 here) and the CAREX cases of SciPy's
// scipy/linalg/tests/test_solvers.py. The CARE is 0 = Q + A'X + XA - X G X with G = B R^-1 B'.
// Every example below gives B and R (and Q or Q = C'C) directly, so no factorization of G is
// needed. Closed-form solutions are those of BB01AD (available there for 2.1 and 2.3-2.6).
//
// Not covered: example 1.6 (J-100 jet engine, n = 30: too large to transcribe safely).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>

#include "common/math/care.h"

namespace quad::math {
namespace {

using Eigen::MatrixXd;

/// ||A'X + XA - X B R^-1 B' X + Q||_F / max(1, ||X|| ||A|| + ||Q||), as in care_test.cc.
double scaledResidual(const MatrixXd& a, const MatrixXd& b, const MatrixXd& q, const MatrixXd& r,
                      const MatrixXd& x) {
  const MatrixXd res = a.transpose() * x + x * a - x * b * r.inverse() * b.transpose() * x + q;
  return res.norm() / std::max(1.0, x.norm() * a.norm() + q.norm());
}

/// The properties every returned solution must have (same checks as expectValidSolution in
/// care_test.cc): symmetric, small residual, PSD, A - BK Hurwitz, K = R^-1 B' X. gain_tol is
/// the relative tolerance of the last check; both sides apply R^-1, so it must allow for
/// about u cond(R) when R is ill conditioned.
void expectCareSolutionProperties(const MatrixXd& a, const MatrixXd& b, const MatrixXd& q,
                                  const MatrixXd& r,
                                  const CareResult<Eigen::Dynamic, Eigen::Dynamic>& s,
                                  double tol = 1e-10, double gain_tol = 1e-12) {
  const MatrixXd& x = s.x;
  EXPECT_LE((x - x.transpose()).cwiseAbs().maxCoeff(), 1e-14 * std::max(1.0, x.norm()));
  EXPECT_LE(scaledResidual(a, b, q, r, x), tol);
  EXPECT_LE(s.relative_residual, tol);
  const Eigen::SelfAdjointEigenSolver<MatrixXd> xe(x);
  EXPECT_GE(xe.eigenvalues().minCoeff(), -1e-10 * std::max(1.0, x.norm()));
  const Eigen::EigenSolver<MatrixXd> ce(a - b * s.k, false);
  EXPECT_LT(ce.eigenvalues().real().maxCoeff(), 0.0);
  EXPECT_LE((s.k - r.inverse() * b.transpose() * x).norm(), gain_tol * std::max(1.0, s.k.norm()));
}

/// 2-norm condition number of a symmetric positive definite matrix.
double spdConditionNumber(const MatrixXd& m) {
  const Eigen::SelfAdjointEigenSolver<MatrixXd> e(m);
  return e.eigenvalues().maxCoeff() / e.eigenvalues().minCoeff();
}

/// Relative tolerance of the gain check for an ill-conditioned R: ten times u cond(R).
double gainToleranceFor(const MatrixXd& r) {
  return std::max(1e-12, 10.0 * std::numeric_limits<double>::epsilon() * spdConditionNumber(r));
}

/// Solves, checks the properties, and checks ||X - X_exact||_F / ||X_exact||_F <= tol. Also
/// checks that X_exact itself solves the equation, which guards the transcribed data.
void expectMatchesClosedForm(const MatrixXd& a, const MatrixXd& b, const MatrixXd& q,
                             const MatrixXd& r, const MatrixXd& x_exact, double tol) {
  EXPECT_LE(scaledResidual(a, b, q, r, x_exact), 1e-14) << "closed form does not fit the data";
  const auto s = solveCare(a, b, q, r);
  const double rel_err = (s.x - x_exact).norm() / x_exact.norm();
  EXPECT_LE(rel_err, tol) << "X =\n" << s.x << "\nX_exact =\n" << x_exact;
  expectCareSolutionProperties(a, b, q, r, s);
}

// ------------------------------------------------------------------------------------------
// Section 1: parameter-free examples.

/// Indefinite Q: X need not be PSD; the stabilizing solution is judged by its residual,
/// symmetry and the closed loop.
void expectStabilizingSolution(const MatrixXd& a, const MatrixXd& b, const MatrixXd& q,
                               const MatrixXd& r) {
  const auto s = solveCare(a, b, q, r);
  EXPECT_EQ((s.x - s.x.transpose()).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_LE(scaledResidual(a, b, q, r, s.x), 1e-13);
  const Eigen::EigenSolver<MatrixXd> ce(a - b * s.k, false);
  EXPECT_LT(ce.eigenvalues().real().maxCoeff(), 0.0);
  EXPECT_LE((s.k - r.inverse() * b.transpose() * s.x).norm(), 1e-12 * std::max(1.0, s.k.norm()));
}

TEST(Carex, Example1_3AircraftWithIndefiniteWeightIsSolved) {
  // CAREX 1.3: Beale & Shafai (1989), model of an L-1011 aircraft; n = 4, m = 2, R = I.
  // (A and B are also used with Q = I in care_test.cc, FourStateTwoInputAircraftModel.)
  // The published Q (3 decimals) is slightly indefinite, eigenvalue about -5.1e-4; the
  // stabilizing solution exists and is returned.
  MatrixXd a(4, 4), b(4, 2), q(4, 4);
  a << 0.0, 1.0, 0.0, 0.0, 0.0, -1.89, 0.39, -5.53, 0.0, -0.034, -2.98, 2.43, 0.034, -0.0011, -0.99,
      -0.21;
  b << 0.0, 0.0, 0.36, -1.6, -0.95, -0.032, 0.03, 0.0;
  q << 2.313, 2.727, 0.688, 0.023, 2.727, 4.271, 1.148, 0.323, 0.688, 1.148, 0.313, 0.102, 0.023,
      0.323, 0.102, 0.083;
  const MatrixXd r = MatrixXd::Identity(2, 2);
  const Eigen::SelfAdjointEigenSolver<MatrixXd> qe(q);
  EXPECT_LT(qe.eigenvalues().minCoeff(), -1e-4);
  expectStabilizingSolution(a, b, q, r);
}

TEST(Carex, Example1_4DistillationColumnWithIndefiniteWeightIsSolved) {
  // CAREX 1.4: Bhattacharyya et al. (1983), binary distillation column; n = 8, m = 2, R = I,
  // Q = [I, Q12; Q12', 0.1 I]. Its principal submatrix on states 1 and 5 is [1 0.5; 0.5 0.1]
  // (determinant -0.15), so Q is indefinite (eigenvalue about -0.137); the stabilizing
  // solution exists and is returned.
  MatrixXd a(8, 8), b(8, 2), q(8, 8);
  a << -0.991, 0.529, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.522, -1.051, 0.596, 0.0, 0.0, 0.0, 0.0, 0.0,
      0.0, 0.522, -1.118, 0.596, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.522, -1.548, 0.718, 0.0, 0.0, 0.0,
      0.0, 0.0, 0.0, 0.922, -1.640, 0.799, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.922, -1.721, 0.901, 0.0,
      0.0, 0.0, 0.0, 0.0, 0.0, 0.922, -1.823, 1.021, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.922, -1.943;
  b << 3.84, -2.88, 4.00, -3.04, 37.60, -2.80, 3.08, -2.32, 2.36, -3.32, 2.88, -3.82, 3.08, -4.12,
      3.00, -3.96;
  b *= 1e-3;
  q << 1.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.1, 0.0, 1.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0,
      1.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.1, 0.0, 0.0, 0.1,
      0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.0,
      0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1;
  const MatrixXd r = MatrixXd::Identity(2, 2);
  const Eigen::SelfAdjointEigenSolver<MatrixXd> qe(q);
  EXPECT_LT(qe.eigenvalues().minCoeff(), -0.1);
  expectStabilizingSolution(a, b, q, r);
}

TEST(Carex, Example1_5AmmoniaReactorSatisfiesSolutionProperties) {
  // CAREX 1.5: Patnaik et al. (1980), tubular ammonia reactor; n = 9, m = 3, Q = I, R = I.
  // No closed-form solution; the solver reaches a relative residual of about 1e-15.
  MatrixXd a(9, 9), b(9, 3);
  a << -4.019, 5.120, 0.0, 0.0, -2.082, 0.0, 0.0, 0.0, 0.870, -0.346, 0.986, 0.0, 0.0, -2.340, 0.0,
      0.0, 0.0, 0.970, -7.909, 15.407, -4.069, 0.0, -6.450, 0.0, 0.0, 0.0, 2.680, -21.816, 35.606,
      -0.339, -3.870, -17.800, 0.0, 0.0, 0.0, 7.390, -60.196, 98.188, -7.907, 0.340, -53.008, 0.0,
      0.0, 0.0, 20.400, 0.0, 0.0, 0.0, 0.0, 94.000, -147.200, 0.0, 53.200, 0.0, 0.0, 0.0, 0.0, 0.0,
      0.0, 94.000, -147.200, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 12.800, 0.0, -31.600, 0.0, 0.0, 0.0,
      0.0, 0.0, 12.800, 0.0, 0.0, 18.800, -31.600;
  b << 0.010, -0.011, -0.151, 0.003, -0.021, 0.0, 0.009, -0.059, 0.0, 0.024, -0.162, 0.0, 0.068,
      -0.445, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0;
  const MatrixXd q = MatrixXd::Identity(9, 9);
  const MatrixXd r = MatrixXd::Identity(3, 3);
  const auto s = solveCare(a, b, q, r);
  expectCareSolutionProperties(a, b, q, r, s, 1e-12);
}

// ------------------------------------------------------------------------------------------
// Section 2: parameter-dependent examples of fixed size.

// CAREX 2.1: Arnold & Laub (1984), example 1; (A, B) becomes unstabilizable as eps -> 0
// (default eps = 1e-6). A = diag(1, -2), B = [eps; 0], R = 1, Q = C'C with C = [1 1].
// X = [(1 + s)/eps^2, 1/(2 + s); 1/(2 + s), (1 - eps^2 x12^2)/4], s = sqrt(1 + eps^2).
void checkExample2_1(double eps, double tol) {
  SCOPED_TRACE(::testing::Message() << "CAREX 2.1, eps = " << eps);
  MatrixXd a(2, 2), b(2, 1), x(2, 2);
  a << 1.0, 0.0, 0.0, -2.0;
  b << eps, 0.0;
  const MatrixXd q = MatrixXd::Ones(2, 2);
  const MatrixXd r = MatrixXd::Identity(1, 1);
  const double s = std::hypot(1.0, eps);
  const double x12 = 1.0 / (2.0 + s);
  x << (1.0 + s) / (eps * eps), x12, x12, (1.0 - eps * eps * x12 * x12) / 4.0;
  expectMatchesClosedForm(a, b, q, r, x, tol);
}

TEST(Carex, Example2_1MatchesClosedFormForModerateEpsilon) {
  for (double eps : {1.0, 0.1}) checkExample2_1(eps, 1e-10);
}

TEST(Carex, Example2_1MatchesClosedFormForSmallEpsilon) {
  // ||X|| ~ 2 / eps^2 (up to 2e16 here); the normwise relative error stays near roundoff
  // (observed <= 4e-16), so the 1e-10 target is kept down to eps = 1e-8.
  for (double eps : {1e-2, 1e-4, 1e-6, 1e-8}) checkExample2_1(eps, 1e-10);
}

// CAREX 2.2: Arnold & Laub (1984), example 3; the control weighting R becomes singular as
// eps -> 0 (default eps = 1e-8). A = diag(-0.1, -0.02), B = [0.1 0; 0.001 0.01],
// R = [1 + eps, 1; 1, 1], Q = C'C with C = [10 100]. No closed-form solution.
void makeExample2_2(double eps, MatrixXd* a, MatrixXd* b, MatrixXd* q, MatrixXd* r) {
  MatrixXd c(1, 2);
  a->resize(2, 2);
  b->resize(2, 2);
  r->resize(2, 2);
  *a << -0.1, 0.0, 0.0, -0.02;
  *b << 0.1, 0.0, 0.001, 0.01;
  *r << 1.0 + eps, 1.0, 1.0, 1.0;
  c << 10.0, 100.0;
  *q = c.transpose() * c;
}

TEST(Carex, Example2_2SatisfiesSolutionPropertiesForWellConditionedR) {
  for (double eps : {1.0, 1e-2}) {
    SCOPED_TRACE(::testing::Message() << "CAREX 2.2, eps = " << eps);
    MatrixXd a, b, q, r;
    makeExample2_2(eps, &a, &b, &q, &r);
    const auto s = solveCare(a, b, q, r);
    expectCareSolutionProperties(a, b, q, r, s, 1e-12);
  }
}

TEST(Carex, Example2_2NearlySingularRStillYieldsAValidSolution) {
  // cond(R) ~ 4 / eps. Applying R^-1 (in the solver and in the checks) costs about u cond(R)
  // in relative accuracy, i.e. ~1e-9 at eps = 1e-6; observed residuals are <= 1.1e-10 (check)
  // and <= 1.2e-11 (solver), so the residual tolerance is 1e-9, and the gain check allows
  // 10 u cond(R) (observed K discrepancies 3e-12 and 1e-10 relative).
  for (double eps : {1e-4, 1e-6}) {
    SCOPED_TRACE(::testing::Message() << "CAREX 2.2, eps = " << eps);
    MatrixXd a, b, q, r;
    makeExample2_2(eps, &a, &b, &q, &r);
    const auto s = solveCare(a, b, q, r);
    expectCareSolutionProperties(a, b, q, r, s, 1e-9, gainToleranceFor(r));
  }
}

TEST(Carex, Example2_2DefaultEpsilonIsSolvedWhenToleranceMatchesCondR) {
  // At the collection's default eps = 1e-8, u cond(R) ~ 2.2e-16 * 4e8 ~ 9e-8 bounds the
  // attainable relative residual; the solver reaches ~1.3e-9, above its default tolerance 1e-10,
  // so with default options it throws kInaccurate. With the tolerance set to what cond(R)
  // permits it returns the stabilizing solution (closed-loop abscissa about -0.7). The gain
  // check allows 10 u cond(R) ~ 9e-7 (observed 1.1e-8).
  const double eps = 1e-8;
  MatrixXd a, b, q, r;
  makeExample2_2(eps, &a, &b, &q, &r);
  CareOptions options;
  options.residual_tolerance = 1e-7;
  const auto s = solveCare(a, b, q, r, options);
  expectCareSolutionProperties(a, b, q, r, s, 1e-7, gainToleranceFor(r));
}

// CAREX 2.3: Kenney, Laub & Wette (1989), example 2; the CARE becomes ill conditioned as
// eps -> infinity (default eps = 1e6). A = [0 eps; 0 0], B = [0; 1], Q = I, R = 1.
// X = [s/eps, 1; 1, s], s = sqrt(1 + 2 eps).
void checkExample2_3(double eps, double tol) {
  SCOPED_TRACE(::testing::Message() << "CAREX 2.3, eps = " << eps);
  MatrixXd a(2, 2), b(2, 1), x(2, 2);
  a << 0.0, eps, 0.0, 0.0;
  b << 0.0, 1.0;
  const MatrixXd q = MatrixXd::Identity(2, 2);
  const MatrixXd r = MatrixXd::Identity(1, 1);
  const double s = std::sqrt(1.0 + 2.0 * eps);
  x << s / eps, 1.0, 1.0, s;
  expectMatchesClosedForm(a, b, q, r, x, tol);
}

TEST(Carex, Example2_3MatchesClosedFormForModerateEpsilon) {
  for (double eps : {0.1, 1.0, 10.0}) checkExample2_3(eps, 1e-10);
}

TEST(Carex, Example2_3MatchesClosedFormForLargeEpsilon) {
  // Including the default eps = 1e6; observed normwise errors are <= 3e-16.
  for (double eps : {1e3, 1e6, 1e8}) checkExample2_3(eps, 1e-10);
}

// CAREX 2.4: Bai & Qian (1994); the Hamiltonian's eigenvalues +-sqrt(2) eps approach the
// imaginary axis as eps -> 0 (default eps = 1e-7). A = [1 + eps, 1; 1, 1 + eps], B = R = I,
// Q = eps^2 I. X = [x1 x2; x2 x1] with x1 = (2 (1 + eps) + sqrt(2) (sqrt((1 + eps)^2 + 1) + eps))
// / 2 and x2 = x1 / (x1 - (1 + eps)).
void checkExample2_4(double eps, double tol) {
  SCOPED_TRACE(::testing::Message() << "CAREX 2.4, eps = " << eps);
  MatrixXd a(2, 2), x(2, 2);
  const double d = 1.0 + eps;
  a << d, 1.0, 1.0, d;
  const MatrixXd b = MatrixXd::Identity(2, 2);
  const MatrixXd r = MatrixXd::Identity(2, 2);
  const MatrixXd q = eps * eps * MatrixXd::Identity(2, 2);
  const double x1 = (2.0 * d + std::sqrt(2.0) * (std::sqrt(d * d + 1.0) + eps)) / 2.0;
  const double x2 = x1 / (x1 - d);
  x << x1, x2, x2, x1;
  expectMatchesClosedForm(a, b, q, r, x, tol);
}

TEST(Carex, Example2_4MatchesClosedFormForModerateEpsilon) {
  for (double eps : {1.0, 0.1}) checkExample2_4(eps, 1e-10);
}

TEST(Carex, Example2_4MatchesClosedFormAsHamiltonianEigenvaluesApproachImaginaryAxis) {
  // The closed-loop eigenvalue -sqrt(2) eps makes the forward error grow like u / eps
  // (observed 1.2e-14, 4.5e-14, 2.8e-13); at eps = 1e-4 the bound u / eps ~ 1e-12 is still
  // within 1e-10.
  for (double eps : {1e-2, 1e-3, 1e-4}) checkExample2_4(eps, 1e-10);
}

// For eps <= 1e-5, including the collection's default eps = 1e-7, Q = eps^2 I is tiny but
// positive definite, so (Q, A) is detectable and X ~ [2 2; 2 2]. (Regression test: the PBH
// detectability test once compared the singular values of [A - lambda I; Q] with an absolute
// threshold and refused this case; Q is now scaled to the norm of A first.) The expected
// accuracy u / (sqrt(2) eps) ~ 1.6e-9 at eps = 1e-7 motivates the 1e-8 tolerance.
TEST(Carex, Example2_4MatchesClosedFormAtDefaultEpsilon) {
  for (double eps : {1e-5, 1e-6, 1e-7}) checkExample2_4(eps, 1e-8);
}

}  // namespace
}  // namespace quad::math
