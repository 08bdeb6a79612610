#pragma once

// The 20 CAREX examples of SciPy's test_solve_continuous_are (1995 numbering, default
// parameters; Benner, Laub, Mehrmann, SPC 95_22; Abels, Benner, SLICOT WN 1999-14) with SciPy's
// decimals, shared by tests/unit/carex_suite_test.cc and bench/sdre_bench.cc. Examples 6, 15,
// 18, 19 and 20 are read from tests/data/carex (see the README there) under QUAD_SOURCE_DIR.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cstdio>
#include <fstream>
#include <initializer_list>
#include <stdexcept>
#include <string>

namespace quad::math::carex {

using Eigen::MatrixXd;

/// SciPy's known failures, which it does not grade.
constexpr int kUngraded[] = {7, 12, 17, 19, 20};

struct Example {
  MatrixXd a, b, q, r;
  int decimals;  ///< SciPy's min_decimal; -1: ungraded (SciPy known failure)
};

inline MatrixXd readMatrix(const std::string& name) {
  const std::string path = std::string(QUAD_SOURCE_DIR) + "/tests/data/carex/" + name + ".txt";
  std::ifstream in(path);
  Eigen::Index rows = 0, cols = 0, nnz = 0;
  if (!(in >> rows >> cols >> nnz)) throw std::runtime_error("cannot read " + path);
  MatrixXd m = MatrixXd::Zero(rows, cols);
  for (Eigen::Index k = 0; k < nnz; ++k) {
    Eigen::Index i = 0, j = 0;
    double v = 0.0;
    in >> i >> j >> v;
    m(i, j) = v;
  }
  if (!in) throw std::runtime_error("truncated CAREX file " + path);
  return m;
}

inline Example fromFiles(int number, int decimals) {
  char prefix[16];
  std::snprintf(prefix, sizeof prefix, "carex%02d_", number);
  return {readMatrix(std::string(prefix) + "A"), readMatrix(std::string(prefix) + "B"),
          readMatrix(std::string(prefix) + "Q"), readMatrix(std::string(prefix) + "R"), decimals};
}

inline MatrixXd mat(Eigen::Index rows, Eigen::Index cols, std::initializer_list<double> v) {
  MatrixXd m(rows, cols);
  auto it = v.begin();
  for (Eigen::Index i = 0; i < rows; ++i) {
    for (Eigen::Index j = 0; j < cols; ++j) m(i, j) = *it++;
  }
  return m;
}

inline MatrixXd diag(std::initializer_list<double> v) {
  Eigen::VectorXd d(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double x : v) d(i++) = x;
  return d.asDiagonal();
}

inline MatrixXd scalar(double v) { return MatrixXd::Constant(1, 1, v); }

/// Example `number` (1..20) of SciPy's list with SciPy's decimals.
inline Example example(int number) {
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
    default: throw std::invalid_argument("no CAREX example " + std::to_string(number));
  }
}

/// SciPy's normalisation: ||Res||_F / (||Q||_F + 2 ||A'X||_F + ||X S X||_F),
/// Res = X A + A'X + Q - X B R^-1 B' X.
inline double normalisedResidual(const Example& e, const MatrixXd& x) {
  const MatrixXd xb = x * e.b;
  const MatrixXd quad = xb * e.r.ldlt().solve(xb.transpose());
  const MatrixXd res = x * e.a + e.a.transpose() * x + e.q - quad;
  return res.norm() / (e.q.norm() + 2.0 * (e.a.transpose() * x).norm() + quad.norm());
}

}  // namespace quad::math::carex
