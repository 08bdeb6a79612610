// The 20 CAREX examples of SciPy's test_solve_continuous_are (1995 numbering, default
// parameters; Benner, Laub, Mehrmann, SPC 95_22; Abels, Benner, SLICOT WN 1999-14), each solved
// by solveCare() with default options and judged by SciPy's per-example criterion: every entry
// of Res(X) = X A + A'X + Q - X B R^-1 B' X below 1.5 * 10^-D, D the example's decimals. The
// five examples SciPy marks as known failures (7, 12, 17, 19, 20) have no criterion; for them
// the test prints the normalised residual ||Res||_F / (||Q||_F + 2 ||A'X||_F + ||X S X||_F) and
// checks only what every returned solution must satisfy (symmetric, A - B K Hurwitz).
// Examples 6, 15, 18, 19 and 20 are read from tests/data/carex (see the README there).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <limits>
#include <string>

#include "common/math/care.h"
#include "tests/unit/carex_examples.h"

namespace quad::math {
namespace {

using Eigen::MatrixXd;
using carex::Example;
using carex::example;

class CarexSuite : public ::testing::TestWithParam<int> {};

TEST(CarexSuite, Example11HasNoStabilizingSolutionAndIsRefusedAsSuch) {
  // The Hamiltonian [A, -B B'; -Q, -A'] of example 11 has the characteristic polynomial
  // (lambda^2 + 1)^2 (exact integer arithmetic): eigenvalues +-i, each twice. The closed loop
  // A - B K of every solution has eigenvalues among them, so no solution is stabilizing. SciPy's
  // test grades the residual of the solution SciPy returns (closed loop +-i, stable only by
  // rounding); this solver promises a stabilizing X and names the true cause instead.
  const Example e = example(11);
  Eigen::Matrix4d h;
  h << e.a, -e.b * e.b.transpose(), -e.q, -e.a.transpose();
  // Coefficients of det(lambda I - H) = lambda^4 + c3 lambda^3 + ... by Faddeev-LeVerrier.
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  double c = 1.0;
  double coeffs[5] = {1, 0, 0, 0, 0};
  for (int k = 1; k <= 4; ++k) {
    m = h * m + c * Eigen::Matrix4d::Identity();
    c = -(h * m).trace() / k;
    coeffs[k] = c;
  }
  EXPECT_EQ(coeffs[1], 0.0);
  EXPECT_EQ(coeffs[2], 2.0);
  EXPECT_EQ(coeffs[3], 0.0);
  EXPECT_EQ(coeffs[4], 1.0);
  try {
    solveCare(e.a, e.b, e.q, e.r);
    ADD_FAILURE() << "expected a refusal";
  } catch (const RiccatiError& err) {
    EXPECT_EQ(err.kind(), RiccatiErrorKind::kImaginaryAxisEigenvalues) << err.what();
  }
}

TEST_P(CarexSuite, MeetsSciPysCriterionOrPrintsItsResidual) {
  const int number = GetParam();
  const Example e = example(number);
  ASSERT_GT(e.a.rows(), 0);
  const auto s = solveCare(e.a, e.b, e.q, e.r);
  const MatrixXd xb = s.x * e.b;
  const MatrixXd res =
      s.x * e.a + e.a.transpose() * s.x + e.q - xb * e.r.ldlt().solve(xb.transpose());
  const double normalised = carex::normalisedResidual(e, s.x);
  std::printf("CAREX %2d: n = %3d, max |Res| = %.3g, normalised residual %.3g, "
              "sign iterations %d, Newton steps %d\n",
              number, static_cast<int>(e.a.rows()), res.cwiseAbs().maxCoeff(), normalised,
              s.sign_iterations, s.newton_iterations);
  EXPECT_LE((s.x - s.x.transpose()).cwiseAbs().maxCoeff(), 1e-14 * s.x.cwiseAbs().maxCoeff());
  EXPECT_LT(s.closed_loop_abscissa, 0.0);
  if (e.decimals >= 0) {
    EXPECT_LT(res.cwiseAbs().maxCoeff(), 1.5 * std::pow(10.0, -e.decimals))
        << "SciPy's criterion for example " << number << ": " << e.decimals << " decimals";
  }
}

// Example 20 (n = 421, ||A||_F = 6.1e11), one of SciPy's known failures: no criterion, and
// SLICOT SB02MD fails on it too (INFO = 3, normalised residual 0.71; BM_CarexExample20 in
// bench/sdre_bench.cc). What is required: a returned solution passes every check of one
// (symmetric, closed loop Hurwitz, a small normalised residual), and a refusal names a cause
// of the problem, never a shape or input error. The solver refuses it: at this ||A|| the modes
// with |Re| below about 1.35 are within rounding of the imaginary axis (1e4 eps ||A||_F), and
// the PBH test finds one of them uncontrollable. One solve takes about 13 s in Release: the
// sanitizer builds (3-10 times slower) leave it out.
TEST(CarexSuite, Example20IsSolvedWithSmallResidualOrRefusedWithItsCause) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "one solve of n = 421 takes about 13 s in Release";
#else
  const Example e = example(20);
  ASSERT_EQ(e.a.rows(), 421);
  try {
    const auto s = solveCare(e.a, e.b, e.q, e.r);
    const double normalised = carex::normalisedResidual(e, s.x);
    std::printf("CAREX 20: solved, normalised residual %.3g\n", normalised);
    EXPECT_LE((s.x - s.x.transpose()).cwiseAbs().maxCoeff(), 1e-14 * s.x.cwiseAbs().maxCoeff());
    EXPECT_LT(s.closed_loop_abscissa, 0.0);
    EXPECT_LT(normalised, 1e-8);
  } catch (const RiccatiError& err) {
    std::printf("CAREX 20: refused: %s\n", err.what());
    EXPECT_EQ(err.kind(), RiccatiErrorKind::kNotStabilizable) << err.what();
  }
#endif
}

// Example 11 and example 20 have their own tests above.
INSTANTIATE_TEST_SUITE_P(Carex, CarexSuite,
                         ::testing::Values(1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 12, 13, 14, 15, 16, 17,
                                           18, 19),
                         [](const ::testing::TestParamInfo<int>& param_info) {
                           return "Example" + std::to_string(param_info.param);
                         });

}  // namespace
}  // namespace quad::math
