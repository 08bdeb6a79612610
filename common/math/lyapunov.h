#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <complex>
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

namespace detail {
/// Largest n for which solveLyapunov() uses the packed Kronecker system: at these sizes its
/// 21 x 21 (n = 6) LU is faster than a Schur decomposition, and with fixed sizes it allocates
/// nothing. Above it, Bartels-Stewart (O(n^3)).
constexpr int kKroneckerMaxN = 8;

inline void throwLyapunovShape(Eigen::Index ar, Eigen::Index ac, Eigen::Index cr, Eigen::Index cc) {
  throw RiccatiError(RiccatiErrorKind::kShape,
                     "Lyapunov: A must be square and C the same size as A (A is " +
                         std::to_string(ar) + "x" + std::to_string(ac) + ", C is " +
                         std::to_string(cr) + "x" + std::to_string(cc) + ")");
}
}  // namespace detail

/// The packed Kronecker form of the Lyapunov operator X -> A' X + X A on symmetric n x n X
/// (n <= detail::kKroneckerMaxN), factorized once by LU with partial pivoting: the n(n+1)/2
/// independent equations of the upper triangle form a dense system. O(n^6) time and O(n^4)
/// memory to factorize, O(n^4) per solve; no heap allocation with a fixed N. One factorization
/// serves several right-hand sides (CareSolver::solveFrom() keeps one across the steps of a
/// sequence of nearby equations).
template <int N>
class KroneckerLyapunov {
 public:
  using MatN = Eigen::Matrix<double, N, N>;

  /// Factorizes the operator of A (n x n, finite).
  /// @throws RiccatiError(kShape) if A is not square or n > detail::kKroneckerMaxN,
  ///         (kSingularLyapunov) when the smallest/largest LU pivot is below n(n+1)/2 * eps
  ///         (the factorization is then cleared).
  template <typename MatA>
  void factorize(const Eigen::MatrixBase<MatA>& a) {
    const Eigen::Index n = a.rows();
    valid_ = false;
    if (a.cols() != n || n > detail::kKroneckerMaxN) {
      detail::throwLyapunovShape(a.rows(), a.cols(), n, n);
    }
    const Eigen::Index p = n * (n + 1) / 2;
    MatP l = MatP::Zero(p, p);
    for (Eigen::Index j = 0; j < n; ++j) {
      for (Eigen::Index i = 0; i <= j; ++i) {
        const Eigen::Index row = detail::packedIndex(i, j);
        // (A' X)(i,j) = sum_k A(k,i) X(k,j);  (X A)(i,j) = sum_k X(i,k) A(k,j).
        for (Eigen::Index k = 0; k < n; ++k) {
          l(row, detail::packedIndex(k, j)) += a(k, i);
          l(row, detail::packedIndex(i, k)) += a(k, j);
        }
      }
    }
    lu_.compute(l);
    // Singularity test on the pivots of U: cheap (a condition estimate would cost more than the
    // factorization) and sufficient here, since every caller checks its own residual afterwards.
    const auto pivots = lu_.matrixLU().diagonal().cwiseAbs();
    const double pivot_ratio = pivots.minCoeff() / pivots.maxCoeff();
    if (!(pivot_ratio > static_cast<double>(p) * std::numeric_limits<double>::epsilon())) {
      throw RiccatiError(RiccatiErrorKind::kSingularLyapunov,
                         "Lyapunov operator is singular (pivot ratio " +
                             detail::formatNumber(pivot_ratio) +
                             "): A has eigenvalues with lambda_i + lambda_j = 0");
    }
    n_ = n;
    valid_ = true;
  }

  /// True after a successful factorize() and before clear().
  bool valid() const { return valid_; }
  void clear() { valid_ = false; }

  /// X (n x n, exactly symmetric) with A' X + X A + C = 0 for the factorized A; C n x n
  /// symmetric (only its upper triangle is read).
  /// @pre valid(); @throws RiccatiError(kShape) if C is not n x n.
  template <typename MatC>
  MatN solve(const Eigen::MatrixBase<MatC>& c) const {
    const Eigen::Index n = n_;
    if (c.rows() != n || c.cols() != n) detail::throwLyapunovShape(n, n, c.rows(), c.cols());
    const Eigen::Index p = n * (n + 1) / 2;
    VecP rhs(p);
    for (Eigen::Index j = 0; j < n; ++j) {
      for (Eigen::Index i = 0; i <= j; ++i) rhs(detail::packedIndex(i, j)) = -c(i, j);
    }
    const VecP packed = lu_.solve(rhs);
    MatN x(n, n);
    for (Eigen::Index j = 0; j < n; ++j) {
      for (Eigen::Index i = 0; i <= j; ++i) {
        x(i, j) = packed(detail::packedIndex(i, j));
        x(j, i) = x(i, j);
      }
    }
    return x;
  }

 private:
  static constexpr int kP = detail::symSize(N);
  using MatP = Eigen::Matrix<double, kP, kP>;
  using VecP = Eigen::Matrix<double, kP, 1>;
  Eigen::PartialPivLU<MatP> lu_;
  Eigen::Index n_ = 0;
  bool valid_ = false;
};

/// Packed Kronecker method for A' X + X A + C = 0 (contract of solveLyapunov()), by one
/// KroneckerLyapunov factorization: for n <= detail::kKroneckerMaxN only.
/// @throws RiccatiError(kShape) on mismatched shapes, (kSingularLyapunov) when the
///         smallest/largest LU pivot is below n(n+1)/2 * eps.
template <typename MatA, typename MatC>
Eigen::Matrix<double, MatA::RowsAtCompileTime, MatA::ColsAtCompileTime> solveLyapunovKronecker(
    const Eigen::MatrixBase<MatA>& a, const Eigen::MatrixBase<MatC>& c) {
  const Eigen::Index n = a.rows();
  if (a.cols() != n || c.rows() != n || c.cols() != n) {
    detail::throwLyapunovShape(a.rows(), a.cols(), c.rows(), c.cols());
  }
  KroneckerLyapunov<MatA::RowsAtCompileTime> op;
  op.factorize(a);
  return op.solve(c);
}

/// Bartels-Stewart method for A' X + X A + C = 0 (contract of solveLyapunov()) on the complex
/// Schur form A = U T U^H (T upper triangular): T^H Y + Y T = -U^H C U is solved column by
/// column by forward substitution, X = Re(U Y U^H). O(n^3) time, O(n^2) memory.
/// @throws RiccatiError(kSingularLyapunov) when min |conj(t_ii) + t_jj| <= 4 n eps max|t_kl|,
///         (kInaccurate) if the Schur iteration fails.
template <typename MatA, typename MatC>
Eigen::Matrix<double, MatA::RowsAtCompileTime, MatA::ColsAtCompileTime> solveLyapunovSchur(
    const Eigen::MatrixBase<MatA>& a, const Eigen::MatrixBase<MatC>& c) {
  constexpr int kN = MatA::RowsAtCompileTime;
  using MatN = Eigen::Matrix<double, kN, kN>;
  using MatCN = Eigen::Matrix<std::complex<double>, kN, kN>;
  using VecCN = Eigen::Matrix<std::complex<double>, kN, 1>;
  const Eigen::Index n = a.rows();
  if (a.cols() != n || c.rows() != n || c.cols() != n) {
    detail::throwLyapunovShape(a.rows(), a.cols(), c.rows(), c.cols());
  }
  const Eigen::ComplexSchur<MatN> schur(MatN(a), /*computeU=*/true);
  if (schur.info() != Eigen::Success) {
    throw RiccatiError(RiccatiErrorKind::kInaccurate,
                       "Lyapunov: the Schur iteration on A did not converge");
  }
  const MatCN& t = schur.matrixT();
  const MatCN& u = schur.matrixU();
  const double t_scale = std::max(t.cwiseAbs().maxCoeff(), std::numeric_limits<double>::min());
  const Eigen::Matrix<std::complex<double>, kN, 1> d = t.diagonal();
  // Smallest |conj(lambda_i) + lambda_j| over all pairs.
  double min_sep = std::numeric_limits<double>::infinity();
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = 0; i <= j; ++i) {
      min_sep = std::min(min_sep, std::abs(std::conj(d(i)) + d(j)));
    }
  }
  if (!(min_sep > 4.0 * static_cast<double>(n) * std::numeric_limits<double>::epsilon() *
                      t_scale)) {
    throw RiccatiError(RiccatiErrorKind::kSingularLyapunov,
                       "Lyapunov operator is singular (min |lambda_i + lambda_j| = " +
                           detail::formatNumber(min_sep) + " against max |T| = " +
                           detail::formatNumber(t_scale) +
                           "): A has eigenvalues with lambda_i + lambda_j = 0");
  }
  // F = -U^H C U, then column j: (T^H + t_jj I) y_j = f_j - sum_{k<j} t_kj y_k.
  const MatN c_sym = c.template triangularView<Eigen::Upper>().toDenseMatrix() +
                     c.template triangularView<Eigen::StrictlyUpper>().toDenseMatrix().transpose();
  MatCN y = -(u.adjoint() * c_sym.template cast<std::complex<double>>() * u);
  VecCN rhs(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    rhs = y.col(j);
    if (j > 0) rhs.noalias() -= y.leftCols(j) * t.col(j).head(j);
    // Lower-triangular forward substitution with L = T^H + t_jj I.
    for (Eigen::Index i = 0; i < n; ++i) {
      std::complex<double> s = rhs(i);
      if (i > 0) s -= (t.col(i).head(i).adjoint() * y.col(j).head(i)).value();
      y(i, j) = s / (std::conj(t(i, i)) + t(j, j));
    }
  }
  const MatCN xc = u * y * u.adjoint();
  MatN x = xc.real();
  x = 0.5 * (x + x.transpose()).eval();
  return x;
}

/// Solves the continuous Lyapunov equation  A' X + X A + C = 0  for symmetric X.
///
/// @param a  n x n. The equation has a unique solution iff lambda_i(A) + lambda_j(A) != 0 for all
///           i, j; when A is Hurwitz and C is PSD, X is PSD.
/// @param c  n x n, symmetric (only its upper triangle is read).
/// @return   X, n x n, exactly symmetric.
/// @throws RiccatiError(kShape) on mismatched shapes, (kSingularLyapunov) when the operator is
///         numerically singular.
///
/// Method: n <= detail::kKroneckerMaxN: solveLyapunovKronecker() (no heap allocation with fixed
/// sizes); larger n: solveLyapunovSchur(), O(n^3).
template <typename MatA, typename MatC>
Eigen::Matrix<double, MatA::RowsAtCompileTime, MatA::ColsAtCompileTime> solveLyapunov(
    const Eigen::MatrixBase<MatA>& a, const Eigen::MatrixBase<MatC>& c) {
  constexpr int kN = MatA::RowsAtCompileTime;
  if constexpr (kN != Eigen::Dynamic && kN <= detail::kKroneckerMaxN) {
    return solveLyapunovKronecker(a, c);
  } else if constexpr (kN != Eigen::Dynamic) {
    return solveLyapunovSchur(a, c);
  } else {
    if (a.rows() <= detail::kKroneckerMaxN && a.rows() == a.cols()) {
      return solveLyapunovKronecker(a, c);
    }
    return solveLyapunovSchur(a, c);
  }
}

}  // namespace quad::math
