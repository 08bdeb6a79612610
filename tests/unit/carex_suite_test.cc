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

namespace quad::math {
namespace {

using Eigen::MatrixXd;

struct Example {
  MatrixXd a, b, q, r;
  int decimals;  ///< SciPy's min_decimal; -1: ungraded (SciPy known failure)
};

MatrixXd readMatrix(const std::string& name) {
  const std::string path = std::string(QUAD_SOURCE_DIR) + "/tests/data/carex/" + name + ".txt";
  std::ifstream in(path);
  Eigen::Index rows = 0, cols = 0, nnz = 0;
  if (!(in >> rows >> cols >> nnz)) {
    ADD_FAILURE() << "cannot read " << path;
    return {};
  }
  MatrixXd m = MatrixXd::Zero(rows, cols);
  for (Eigen::Index k = 0; k < nnz; ++k) {
    Eigen::Index i = 0, j = 0;
    double v = 0.0;
    in >> i >> j >> v;
    m(i, j) = v;
  }
  EXPECT_TRUE(static_cast<bool>(in)) << path;
  return m;
}

Example fromFiles(int number, int decimals) {
  char prefix[16];
  std::snprintf(prefix, sizeof prefix, "carex%02d_", number);
  return {readMatrix(std::string(prefix) + "A"), readMatrix(std::string(prefix) + "B"),
          readMatrix(std::string(prefix) + "Q"), readMatrix(std::string(prefix) + "R"), decimals};
}

MatrixXd mat(Eigen::Index rows, Eigen::Index cols, std::initializer_list<double> v) {
  MatrixXd m(rows, cols);
  auto it = v.begin();
  for (Eigen::Index i = 0; i < rows; ++i) {
    for (Eigen::Index j = 0; j < cols; ++j) m(i, j) = *it++;
  }
  return m;
}

MatrixXd diag(std::initializer_list<double> v) {
  Eigen::VectorXd d(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double x : v) d(i++) = x;
  return d.asDiagonal();
}

MatrixXd scalar(double v) { return MatrixXd::Constant(1, 1, v); }

/// Example `number` (1..20) of SciPy's list with SciPy's decimals.
Example example(int number) {
  switch (number) {
    case 1:
      return {mat(2, 2, {0, 1, 0, 0}), mat(2, 1, {0, 1}), diag({1, 2}), scalar(1), 14};
    case 2:
      return {mat(2, 2, {4, 3, -4.5, -3.5}), mat(2, 1, {1, -1}), mat(2, 2, {9, 6, 6, 4}),
              scalar(1), 12};
    case 3:
      return {mat(4, 4, {0, 1, 0, 0, 0, -1.89, 0.39, -5.53, 0, -0.034, -2.98, 2.43, 0.034,
                         -0.0011, -0.99, -0.21}),
              mat(4, 2, {0, 0, 0.36, -1.6, -0.95, -0.032, 0.03, 0}),
              mat(4, 4, {2.313, 2.727, 0.688, 0.023, 2.727, 4.271, 1.148, 0.323, 0.688, 1.148,
                         0.313, 0.102, 0.023, 0.323, 0.102, 0.083}),
              MatrixXd::Identity(2, 2), 13};
    case 4: {
      MatrixXd a = MatrixXd::Zero(8, 8);
      const double diag_a[] = {-0.991, -1.051, -1.118, -1.548, -1.64, -1.721, -1.823, -1.943};
      const double sup[] = {0.529, 0.596, 0.596, 0.718, 0.799, 0.901, 1.021};
      const double sub[] = {0.522, 0.522, 0.522, 0.922, 0.922, 0.922, 0.922};
      for (int i = 0; i < 8; ++i) a(i, i) = diag_a[i];
      for (int i = 0; i < 7; ++i) {
        a(i, i + 1) = sup[i];
        a(i + 1, i) = sub[i];
      }
      const MatrixXd b = 0.001 * mat(2, 8, {3.84, 4.00, 37.60, 3.08, 2.36, 2.88, 3.08, 3.00,
                                            -2.88, -3.04, -2.80, -2.32, -3.32, -3.82, -4.12,
                                            -3.96})
                                     .transpose();
      MatrixXd q = MatrixXd::Identity(8, 8);
      for (int i = 4; i < 8; ++i) q(i, i) = 0.1;
      q(0, 4) = q(4, 0) = 0.5;
      q(0, 7) = q(7, 0) = 0.1;
      q(1, 4) = q(4, 1) = 0.1;
      q(2, 5) = q(5, 2) = 0.5;
      return {a, b, q, MatrixXd::Identity(2, 2), 14};
    }
    case 5:
      return {mat(9, 9, {-4.019, 5.120, 0, 0, -2.082, 0, 0, 0, 0.870,
                         -0.346, 0.986, 0, 0, -2.340, 0, 0, 0, 0.970,
                         -7.909, 15.407, -4.069, 0, -6.450, 0, 0, 0, 2.680,
                         -21.816, 35.606, -0.339, -3.870, -17.800, 0, 0, 0, 7.390,
                         -60.196, 98.188, -7.907, 0.340, -53.008, 0, 0, 0, 20.400,
                         0, 0, 0, 0, 94.000, -147.200, 0, 53.200, 0,
                         0, 0, 0, 0, 0, 94.000, -147.200, 0, 0,
                         0, 0, 0, 0, 0, 12.800, 0.000, -31.600, 0,
                         0, 0, 0, 0, 12.800, 0.000, 0.000, 18.800, -31.600}),
              mat(9, 3, {0.010, -0.011, -0.151, 0.003, -0.021, 0, 0.009, -0.059, 0, 0.024,
                         -0.162, 0, 0.068, -0.445, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0}),
              MatrixXd::Identity(9, 9), MatrixXd::Identity(3, 3), 11};
    case 6: return fromFiles(6, 6);
    case 7:
      return {diag({1, -2}), mat(2, 1, {1e-6, 0}), MatrixXd::Ones(2, 2), scalar(1), -1};
    case 8:
      return {diag({-0.1, -0.02}), mat(2, 2, {0.1, 0, 0.001, 0.01}),
              mat(2, 2, {100, 1000, 1000, 10000}), mat(2, 2, {1 + 1e-6, 1, 1, 1}), 5};
    case 9:
      return {mat(2, 2, {0, 1e6, 0, 0}), mat(2, 1, {0, 1}), MatrixXd::Identity(2, 2), scalar(1),
              7};
    case 10:
      return {mat(2, 2, {1.0000001, 1, 1, 1.0000001}), MatrixXd::Identity(2, 2),
              MatrixXd::Identity(2, 2), MatrixXd::Identity(2, 2), 14};
    case 11:  // SciPy grades it with 14 decimals; see Example11HasNoStabilizingSolution
      return {mat(2, 2, {3, 1, 4, 2}), mat(2, 1, {1, 1}), mat(2, 2, {-11, -5, -5, -2}),
              scalar(1), 14};
    case 12: {
      const MatrixXd t = mat(3, 3, {1, -2, -2, -2, 1, -2, -2, -2, 1});
      return {mat(3, 3, {7e6, 2e6, 0, 2e6, 6e6, -2e6, 0, -2e6, 5e6}) / 3.0,
              MatrixXd::Identity(3, 3), t * diag({1e-6, 1, 1e6}) * t / 9.0,
              1e6 * MatrixXd::Identity(3, 3), -1};
    }
    case 13:
      return {mat(4, 4, {0, 0.4, 0, 0, 0, 0, 0.345, 0, 0, -0.524e6, -0.465e6, 0.262e6, 0, 0, 0,
                         -1e6}),
              mat(4, 1, {0, 0, 0, 1e6}), diag({1, 0, 1, 0}), scalar(1), 9};
    case 14:
      return {mat(4, 4, {-1e-6, 1, 0, 0, -1, -1e-6, 0, 0, 0, 0, 1e-6, 1, 0, 0, -1, 1e-6}),
              MatrixXd::Ones(4, 1), MatrixXd::Ones(4, 4), scalar(1), 14};
    case 15: return fromFiles(15, 13);
    case 16: {
      MatrixXd a = -2.0 * MatrixXd::Identity(64, 64);
      for (int i = 0; i < 63; ++i) a(i, i + 1) = a(i + 1, i) = 1.0;
      a(0, 63) += 1.0;
      a(63, 0) += 1.0;
      const MatrixXd i64 = MatrixXd::Identity(64, 64);
      return {a, i64, i64, i64, 14};
    }
    case 17: {
      MatrixXd a = MatrixXd::Zero(21, 21);
      for (int i = 0; i < 20; ++i) a(i, i + 1) = 1.0;
      MatrixXd b = MatrixXd::Zero(21, 1);
      b(20, 0) = 1.0;
      MatrixXd q = MatrixXd::Zero(21, 21);
      q(0, 0) = 1.0;
      return {a, b, q, scalar(1), -1};
    }
    case 18: return fromFiles(18, 12);
    case 19: return fromFiles(19, -1);
    case 20: return fromFiles(20, -1);
    default: ADD_FAILURE() << "no example " << number; return {};
  }
}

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
  const MatrixXd quad = xb * e.r.ldlt().solve(xb.transpose());
  const double normalised =
      res.norm() / (e.q.norm() + 2.0 * (e.a.transpose() * s.x).norm() + quad.norm());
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

// Example 11 has its own test above. Example 20 (n = 421) is left to bench/sdre_bench.cc: its
// dense Hamiltonian (842 x 842) takes seconds, too long for the sanitizer stages.
INSTANTIATE_TEST_SUITE_P(Carex, CarexSuite,
                         ::testing::Values(1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 12, 13, 14, 15, 16, 17,
                                           18, 19),
                         [](const ::testing::TestParamInfo<int>& param_info) {
                           return "Example" + std::to_string(param_info.param);
                         });

}  // namespace
}  // namespace quad::math
