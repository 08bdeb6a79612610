#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "common/math/riccati_error.h"

namespace quad::math {

namespace detail {
/// Number of unknowns of a symmetric n x n matrix: n(n+1)/2, or Dynamic.
constexpr int symSize(int n) {
  return n == Eigen::Dynamic ? Eigen::Dynamic : n * (n + 1) / 2;
}
/// %.6g formatting for error messages (std::to_string prints 1e-12 as "0.000000").
inline std::string formatNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}
/// Index of X(i, j), i <= j, in the packed upper triangle (column by column).
inline Eigen::Index packedIndex(Eigen::Index i, Eigen::Index j) {
  return i <= j ? j * (j + 1) / 2 + i : i * (i + 1) / 2 + j;
}
}  // namespace detail

/// Solves the continuous Lyapunov equation  A' X + X A + C = 0  for symmetric X.
///
/// @param a  n x n. The equation has a unique solution iff lambda_i(A) + lambda_j(A) != 0 for all
///           i, j; when A is Hurwitz and C is PSD, X is PSD.
/// @param c  n x n, symmetric (only its upper triangle is read).
/// @return   X, n x n, exactly symmetric.
/// @throws RiccatiError(kShape) on mismatched shapes, (kSingularLyapunov) when the operator is
///         numerically singular (smallest/largest LU pivot below n(n+1)/2 * eps).
///
/// Method: the n(n+1)/2 independent equations of the upper triangle are assembled into a dense
/// linear system and solved by LU with partial pivoting. Cost O(n^6): meant for the small systems
/// of this project (n <= 12 or so); with fixed sizes it allocates nothing.
template <typename MatA, typename MatC>
Eigen::Matrix<double, MatA::RowsAtCompileTime, MatA::ColsAtCompileTime> solveLyapunov(
    const Eigen::MatrixBase<MatA>& a, const Eigen::MatrixBase<MatC>& c) {
  constexpr int kN = MatA::RowsAtCompileTime;
  constexpr int kP = detail::symSize(kN);
  using MatN = Eigen::Matrix<double, kN, kN>;
  using MatP = Eigen::Matrix<double, kP, kP>;
  using VecP = Eigen::Matrix<double, kP, 1>;

  const Eigen::Index n = a.rows();
  if (a.cols() != n || c.rows() != n || c.cols() != n) {
    throw RiccatiError(RiccatiErrorKind::kShape,
                       "Lyapunov: A must be square and C the same size as A (A is " +
                           std::to_string(a.rows()) + "x" + std::to_string(a.cols()) + ", C is " +
                           std::to_string(c.rows()) + "x" + std::to_string(c.cols()) + ")");
  }
  const Eigen::Index p = n * (n + 1) / 2;
  MatP l = MatP::Zero(p, p);
  VecP rhs(p);
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = 0; i <= j; ++i) {
      const Eigen::Index row = detail::packedIndex(i, j);
      // (A' X)(i,j) = sum_k A(k,i) X(k,j);  (X A)(i,j) = sum_k X(i,k) A(k,j).
      for (Eigen::Index k = 0; k < n; ++k) {
        l(row, detail::packedIndex(k, j)) += a(k, i);
        l(row, detail::packedIndex(i, k)) += a(k, j);
      }
      rhs(row) = -c(i, j);
    }
  }
  const Eigen::PartialPivLU<MatP> lu(l);
  // Singularity test on the pivots of U: cheap (a condition estimate would cost more than the
  // factorization) and sufficient here, since every caller checks its own residual afterwards.
  const auto pivots = lu.matrixLU().diagonal().cwiseAbs();
  const double pivot_ratio = pivots.minCoeff() / pivots.maxCoeff();
  if (!(pivot_ratio > static_cast<double>(p) * std::numeric_limits<double>::epsilon())) {
    throw RiccatiError(RiccatiErrorKind::kSingularLyapunov,
                       "Lyapunov operator is singular (pivot ratio " +
                           detail::formatNumber(pivot_ratio) +
                           "): A has eigenvalues with lambda_i + lambda_j = 0");
  }
  const VecP packed = lu.solve(rhs);
  MatN x(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = 0; i <= j; ++i) {
      x(i, j) = packed(detail::packedIndex(i, j));
      x(j, i) = x(i, j);
    }
  }
  return x;
}

}  // namespace quad::math
