#pragma once

// Continuous-time algebraic Riccati equation (CARE)
//
//     A' X + X A - X B R^-1 B' X + Q = 0,
//
// its stabilizing solution X = X' (PSD when Q >= 0) and the optimal gain K = R^-1 B' X (u = -K x).
//
// Two entry points share one set of checks:
//  * CareSolver::solve      cold solve: the equation scaled by X = beta Y, the matrix-sign
//                           function of its Hamiltonian by the determinant-scaled Newton
//                           iteration, the stable invariant subspace by least squares, then
//                           Newton-Kleinman refinement on the unscaled equation;
//  * CareSolver::solveFrom  warm start from a previous solution (classic SDRE solves a sequence
//                           of nearby equations): Newton-Kleinman corrections, with the
//                           factorized Lyapunov operator kept across the sequence in a WarmState
//                           (a chord iteration) and refactorized when it contracts too slowly;
//                           falls back to solve() when the iteration does not reach the tolerance
//                           or the result loses stability.
// Every returned solution has passed a relative-residual check and a closed-loop eigenvalue check
// (max Re eig(A - B K) < 0); otherwise RiccatiError is thrown. No NaN
// gain is ever returned.
//
// Template parameters N (states) and M (inputs) may be fixed (hot path: no heap allocation on
// the warm path) or Eigen::Dynamic (general API, see solveCare()).

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "common/math/lyapunov.h"
#include "common/math/riccati_error.h"

namespace quad::math {

struct CareOptions {
  /// A solution is accepted when ||Res(X)||_F / (||Q||_F + ||A'X + XA||_F + ||XSX||_F) is below
  /// this (S = B R^-1 B'). Well-conditioned problems reach about 1e-15.
  double residual_tolerance = 1e-10;
  int max_sign_iterations = 100;
  /// Newton-Kleinman steps after the sign iteration (each one Lyapunov solve); stops earlier
  /// when the residual no longer decreases.
  int max_refinement_iterations = 6;
  /// Newton-Kleinman corrections tried by solveFrom() before it falls back to a cold solve.
  int max_warm_iterations = 6;
  /// solveFrom() keeps correcting while the relative residual is above this (at most
  /// residual_tolerance) and each correction still reduces it: the accepted X is then as
  /// accurate as an exact Newton step from a nearby guess would leave it, not merely within
  /// residual_tolerance.
  double warm_residual_target = 1e-14;
  /// Scale X = beta Y with beta = sqrt(||Q|| / ||S||) so that the Hamiltonian blocks are balanced.
  bool scale = true;
};

template <int N, int M>
struct CareResult {
  Eigen::Matrix<double, N, N> x;  ///< stabilizing solution, symmetric PSD
  Eigen::Matrix<double, M, N> k;  ///< optimal gain R^-1 B' X
  double relative_residual = 0.0;
  /// Upper bound on the largest real part of eig(A - B K), negative on every returned solution:
  /// from the Lyapunov certificate when X > 0 (see accept()), else the computed eigenvalues'
  /// abscissa, which must be below -n eps ||A - B K||_F.
  double closed_loop_abscissa = std::numeric_limits<double>::quiet_NaN();
  int sign_iterations = 0;    ///< 0 on a warm solve that did not fall back
  int newton_iterations = 0;  ///< Lyapunov solves performed
  /// Lyapunov operators factorized by a warm solve (0 when a kept factorization served every
  /// correction); cold solves leave it 0.
  int lyapunov_factorizations = 0;
  bool warm_started = false;  ///< solveFrom() succeeded without falling back
};

template <int N, int M>
class CareSolver {
 public:
  using MatN = Eigen::Matrix<double, N, N>;
  using MatNM = Eigen::Matrix<double, N, M>;
  using MatMN = Eigen::Matrix<double, M, N>;
  using MatM = Eigen::Matrix<double, M, M>;
  using Result = CareResult<N, M>;

  /// @throws std::invalid_argument if an option is out of range (tolerance not in (0, 1),
  ///         warm target not in (0, tolerance], an iteration limit below 1, a refinement limit
  ///         below 0).
  explicit CareSolver(CareOptions options = {}) : options_(options) {
    if (!(options_.residual_tolerance > 0.0 && options_.residual_tolerance < 1.0) ||
        !(options_.warm_residual_target > 0.0 &&
          options_.warm_residual_target <= options_.residual_tolerance) ||
        options_.max_sign_iterations < 1 || options_.max_refinement_iterations < 0 ||
        options_.max_warm_iterations < 1) {
      throw std::invalid_argument(
          "CareOptions: residual_tolerance must be in (0, 1), warm_residual_target in (0, "
          "residual_tolerance], max_sign_iterations and max_warm_iterations >= 1, "
          "max_refinement_iterations >= 0");
    }
  }
  const CareOptions& options() const { return options_; }

  /// Cold solve: returns the stabilizing solution whenever it exists and can be computed to
  /// residual_tolerance. Q may be indefinite (then X may be indefinite too); with Q >= 0 and
  /// (Q, A) detectable X is the unique PSD solution.
  /// @pre  A n x n, B n x m, Q n x n symmetric, R m x m symmetric PD, all finite.
  ///       The stabilizing solution exists iff (A, B) is stabilizable and the Hamiltonian
  ///       [A, -S; -Q, -A'] has no eigenvalue on the imaginary axis.
  /// @throws RiccatiError: kShape, kNonFinite, kRNotPositiveDefinite, kQNotSymmetric for bad
  ///         input; when the solve fails, the diagnosed cause: kNotStabilizable,
  ///         kNotDetectable (Q >= 0, unobservable mode on the imaginary axis),
  ///         kImaginaryAxisEigenvalues (a Hamiltonian eigenvalue with |Re| <= sqrt(eps) ||H||),
  ///         else kInaccurate (solution exists, problem too ill-conditioned for this method).
  ///         Stabilizability and the Hamiltonian spectrum are examined only after a failure.
  Result solve(const MatN& a, const MatNM& b, const MatN& q, const MatM& r) const;

  /// Warm solve from an approximate solution x0 (n x n, e.g. the previous step's X; its
  /// symmetric part is used). Newton-Kleinman corrections X += D, (A - S X)' D + D (A - S X) +
  /// Res(X) = 0, run from x0 until the relative residual is at most warm_residual_target or a
  /// correction no longer reduces it (x0 itself is kept when it already is within the target);
  /// they converge quadratically when A - S x0 is Hurwitz. The result is accepted when its
  /// residual is at most residual_tolerance and it passes the closed-loop check. If a correction
  /// fails, the tolerance is not reached within max_warm_iterations corrections, or the result
  /// fails the closed-loop check, the cold solve() runs instead
  /// (result.warm_started false). x0 need not be stabilizing: the final checks judge the result.
  /// Same preconditions and exceptions as solve(); a non-finite x0 just means a cold solve, a
  /// wrongly shaped one throws kShape.
  Result solveFrom(const MatN& a, const MatNM& b, const MatN& q, const MatM& r,
                   const MatN& x0) const;

  /// What solveFrom() keeps between the solves of a sequence of nearby equations: the LU
  /// factorization of the packed Lyapunov operator D -> Ac' D + D Ac of the closed loop Ac = A -
  /// S X at some recent iterate (n <= detail::kKroneckerMaxN; for larger n nothing is kept and
  /// every correction is an exact Newton step). A correction with the kept operator is a chord
  /// step: it contracts the residual linearly, by about the relative distance between the kept
  /// and the current closed loop, instead of quadratically, at a fraction of the cost of a new
  /// factorization. Not thread-safe: one per sequence.
  class WarmState {
   public:
    /// Forgets the kept factorization (the next correction factorizes).
    void clear() { op_.clear(); }

   private:
    friend class CareSolver;
    static constexpr bool kKeeps = N == Eigen::Dynamic || N <= detail::kKroneckerMaxN;
    struct Nothing {
      void clear() {}
      bool valid() const { return false; }
    };
    std::conditional_t<kKeeps, KroneckerLyapunov<N>, Nothing> op_;
  };

  /// A correction is taken with the kept operator as long as it reduces the residual at least by
  /// this factor; a slower one, or one that does not reduce it, makes the next correction
  /// factorize the operator at the current iterate (an exact Newton step).
  static constexpr double kChordContraction = 1e-2;

  /// B, Q and R checked and factorized once, for a sequence of equations that differ only in A
  /// (the SDRE loop): prepare(b, q, r) once, then solve(a, p) or solveFrom(a, p, x0) per step.
  struct Prepared {
    MatNM b;        ///< B
    MatMN rinv_bt;  ///< R^-1 B'
    MatN s;         ///< B R^-1 B'
    MatN q;         ///< symmetrized Q
    MatM r;         ///< symmetrized R
  };

  /// Checks and factorizes B (n x m), Q (n x n, symmetric) and R (m x m, symmetric PD).
  /// @throws RiccatiError kShape, kNonFinite, kQNotSymmetric, kRNotPositiveDefinite.
  Prepared prepare(const MatNM& b, const MatN& q, const MatM& r) const;
  /// solve(a, b, q, r) with B, Q, R from prepare(); A n x n finite (kShape, kNonFinite).
  Result solve(const MatN& a, const Prepared& p) const;
  /// solveFrom(a, b, q, r, x0) with B, Q, R from prepare().
  Result solveFrom(const MatN& a, const Prepared& p, const MatN& x0) const;
  /// The same, keeping the Lyapunov factorization in `state` across calls (nullptr: nothing
  /// kept, every correction an exact Newton step). The result obeys the same contract either
  /// way (residual within tolerance, closed-loop check passed, else the cold fallback); the kept
  /// factorization changes how many corrections and factorizations it takes, never what is
  /// accepted.
  Result solveFrom(const MatN& a, const Prepared& p, const MatN& x0, WarmState* state) const;

 private:
  static constexpr int k2N = N == Eigen::Dynamic ? Eigen::Dynamic : 2 * N;
  using Mat2N = Eigen::Matrix<double, k2N, k2N>;
  using Mat2NN = Eigen::Matrix<double, k2N, N>;


  void checkA(const MatN& a, const Prepared& p) const;
  double relativeResidual(const MatN& a, const Prepared& p, const MatN& x, MatN* res) const;
  /// One Newton-Kleinman step: X+ solves (A - S X)' X+ + X+ (A - S X) + Q + X S X = 0.
  MatN newtonStep(const MatN& a, const Prepared& p, const MatN& x) const;
  /// Judges res->x (res->relative_residual already set): fills the gain and the closed-loop
  /// spectral abscissa; returns false unless the residual is within tolerance and every
  /// eigenvalue of A - B K has a negative real part.
  bool accept(const MatN& a, const MatNM& b, const Prepared& p, Result* res) const;
  Result coldSolve(const MatN& a, const MatNM& b, const Prepared& p) const;
  /// Called when the cold solve fails: throws the RiccatiError naming the true cause
  /// ((A, B) not stabilizable; Q >= 0 with an unobservable mode on the imaginary axis; a
  /// Hamiltonian eigenvalue numerically on the axis; otherwise an ill-conditioned problem,
  /// kInaccurate), with `failure` (what went wrong) in the message.
  [[noreturn]] void diagnose(const MatN& a, const MatNM& b, const Prepared& p,
                             const std::string& failure) const;

  CareOptions options_;
};

/// General (heap-allocating) entry point for any sizes. Same contract as CareSolver::solve.
CareResult<Eigen::Dynamic, Eigen::Dynamic> solveCare(const Eigen::MatrixXd& a,
                                                     const Eigen::MatrixXd& b,
                                                     const Eigen::MatrixXd& q,
                                                     const Eigen::MatrixXd& r,
                                                     const CareOptions& options = {});

/// Popov-Belevitch-Hautus tests on the modes with Re(lambda) >= -max(1e-9 max(1, |lambda|),
/// 1e4 eps ||A||_F) (near the axis relative to the mode's size, or within rounding of it).
/// stabilizable: rank [A - lambda I, B] = n; detectable: rank [A - lambda I; C] = n with
/// C = Q^(1/2) (Q symmetric PSD). B and C are scaled to the norm of A first (a positive factor
/// changes neither property), then rank uses a singular-value threshold of 1e-10 * scale.
/// Heap-allocating (cold path only). Return the offending eigenvalue through `mode` if non-null.
bool isStabilizable(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                    std::complex<double>* mode = nullptr);
bool isDetectable(const Eigen::MatrixXd& q, const Eigen::MatrixXd& a,
                  std::complex<double>* mode = nullptr);

// ------------------------------------------------------------------------------------------
// Implementation.

namespace detail {
inline std::string shapeOf(Eigen::Index r, Eigen::Index c) {
  return std::to_string(r) + "x" + std::to_string(c);
}
inline std::string complexToString(std::complex<double> z) {
  return formatNumber(z.real()) + (z.imag() < 0 ? " - " : " + ") +
         formatNumber(std::abs(z.imag())) + "i";
}
}  // namespace detail

template <int N, int M>
typename CareSolver<N, M>::Prepared CareSolver<N, M>::prepare(const MatNM& b, const MatN& q,
                                                              const MatM& r) const {
  const Eigen::Index n = b.rows();
  const Eigen::Index m = b.cols();
  if (q.rows() != n || q.cols() != n || r.rows() != m || r.cols() != m) {
    throw RiccatiError(RiccatiErrorKind::kShape,
                       "CARE needs B n x m, Q n x n, R m x m; got B " +
                           detail::shapeOf(b.rows(), b.cols()) + ", Q " +
                           detail::shapeOf(q.rows(), q.cols()) + ", R " +
                           detail::shapeOf(r.rows(), r.cols()));
  }
  if (n == 0 || m == 0) {
    throw RiccatiError(RiccatiErrorKind::kShape, "CARE needs n >= 1 states and m >= 1 inputs");
  }
  if (!b.allFinite() || !q.allFinite() || !r.allFinite()) {
    throw RiccatiError(RiccatiErrorKind::kNonFinite,
                       "B, Q and R must be finite (NaN or inf found)");
  }
  // Relative tests: scaling Q or R by a positive factor must not change the verdict.
  constexpr double kSymTol = 1e-10;
  const double r_scale = r.cwiseAbs().maxCoeff();
  if ((r - r.transpose()).cwiseAbs().maxCoeff() > kSymTol * r_scale) {
    throw RiccatiError(RiccatiErrorKind::kRNotPositiveDefinite, "R is not symmetric");
  }
  const double q_scale = q.cwiseAbs().maxCoeff();
  if ((q - q.transpose()).cwiseAbs().maxCoeff() > kSymTol * q_scale) {
    throw RiccatiError(RiccatiErrorKind::kQNotSymmetric,
                       "Q is not symmetric (max |Q - Q'| = " +
                           detail::formatNumber((q - q.transpose()).cwiseAbs().maxCoeff()) +
                           ", allowed 1e-10 max |Q|)");
  }
  Prepared p;
  p.b = b;
  p.r = 0.5 * (r + r.transpose());
  p.q = 0.5 * (q + q.transpose());
  const Eigen::LLT<MatM> llt(p.r);
  // Cholesky must succeed with every pivot above sqrt(eps) times the largest, i.e. cond(R)
  // below about 1/eps: R^-1 is formed.
  if (llt.info() != Eigen::Success ||
      !(llt.matrixLLT().diagonal().minCoeff() > std::sqrt(std::numeric_limits<double>::epsilon()) *
                                                    llt.matrixLLT().diagonal().maxCoeff())) {
    throw RiccatiError(RiccatiErrorKind::kRNotPositiveDefinite,
                       "R is not positive definite (Cholesky factorization failed or R is "
                       "singular to working precision)");
  }
  p.rinv_bt = llt.solve(b.transpose());
  p.s = b * p.rinv_bt;
  p.s = 0.5 * (p.s + p.s.transpose()).eval();
  return p;
}

template <int N, int M>
void CareSolver<N, M>::checkA(const MatN& a, const Prepared& p) const {
  const Eigen::Index n = p.q.rows();
  if (a.rows() != n || a.cols() != n) {
    throw RiccatiError(RiccatiErrorKind::kShape,
                       "CARE needs A n x n, B n x m, Q n x n, R m x m; got A " +
                           detail::shapeOf(a.rows(), a.cols()) + ", B " +
                           detail::shapeOf(p.b.rows(), p.b.cols()) + ", Q " +
                           detail::shapeOf(p.q.rows(), p.q.cols()) + ", R " +
                           detail::shapeOf(p.r.rows(), p.r.cols()));
  }
  if (!a.allFinite()) {
    throw RiccatiError(RiccatiErrorKind::kNonFinite, "A must be finite (NaN or inf found)");
  }
}

template <int N, int M>
double CareSolver<N, M>::relativeResidual(const MatN& a, const Prepared& p, const MatN& x,
                                          MatN* res) const {
  const MatN atx = a.transpose() * x;
  const MatN lin = atx + atx.transpose();
  const MatN quad = x * p.s * x;
  *res = lin - quad + p.q;
  const double denom = p.q.norm() + lin.norm() + quad.norm();
  return denom > 0.0 ? res->norm() / denom : res->norm();
}

template <int N, int M>
typename CareSolver<N, M>::MatN CareSolver<N, M>::newtonStep(const MatN& a, const Prepared& p,
                                                             const MatN& x) const {
  const MatN ac = a - p.s * x;
  const MatN rhs = p.q + x * p.s * x;
  return solveLyapunov(ac, rhs);
}

template <int N, int M>
bool CareSolver<N, M>::accept(const MatN& a, const MatNM& b, const Prepared& p, Result* res) const {
  if (!res->x.allFinite()) return false;
  res->k = p.rinv_bt * res->x;
  if (!(res->relative_residual <= options_.residual_tolerance)) return false;
  const MatN ac = a - b * res->k;
  // Lyapunov certificate (cheap, no eigenvalues): if X > 0 and M = -(Ac'X + X Ac) > 0, Ac is
  // Hurwitz, and max Re eig(Ac) <= -lambda_min(M) / (2 lambda_max(X)) <= -1 / (2 trace(X)
  // ||L^-1||_F^2) with M = L L'. Both factorizations must have every pivot above sqrt(eps) times
  // the largest (PD with margin). Otherwise (e.g. X indefinite) the eigenvalues decide.
  const double pivot_floor = std::sqrt(std::numeric_limits<double>::epsilon());
  const Eigen::LLT<MatN> x_llt(res->x);
  if (x_llt.info() == Eigen::Success &&
      x_llt.matrixLLT().diagonal().minCoeff() > pivot_floor * x_llt.matrixLLT().diagonal().maxCoeff()) {
    const MatN xac = res->x * ac;
    const MatN m = -(xac + xac.transpose());
    const Eigen::LLT<MatN> m_llt(m);
    if (m_llt.info() == Eigen::Success &&
        m_llt.matrixLLT().diagonal().minCoeff() > pivot_floor * m_llt.matrixLLT().diagonal().maxCoeff()) {
      const MatN l_inv = m_llt.matrixL().solve(MatN::Identity(a.rows(), a.cols()));
      res->closed_loop_abscissa = -1.0 / (2.0 * res->x.trace() * l_inv.squaredNorm());
      return true;
    }
  }
  const Eigen::EigenSolver<MatN> eig(ac, /*computeEigenvectors=*/false);
  if (eig.info() != Eigen::Success) return false;
  res->closed_loop_abscissa = eig.eigenvalues().real().maxCoeff();
  // Stable by more than the rounding error of the computed eigenvalues (about n eps ||Ac||
  // for a well-conditioned spectrum): an abscissa of -1e-20 on a matrix of norm 1 is noise.
  const double margin =
      static_cast<double>(a.rows()) * std::numeric_limits<double>::epsilon() * ac.norm();
  return res->closed_loop_abscissa < -margin;
}

template <int N, int M>
[[noreturn]] void CareSolver<N, M>::diagnose(const MatN& a, const MatNM& b, const Prepared& p,
                                            const std::string& failure) const {
  const Eigen::Index n = a.rows();
  std::complex<double> mode;
  if (!isStabilizable(a, b, &mode)) {
    throw RiccatiError(
        RiccatiErrorKind::kNotStabilizable,
        "(A, B) is not stabilizable: mode lambda = " + detail::complexToString(mode) +
            " is uncontrollable and not stable by more than rounding (Re(lambda) >= "
            "-max(1e-9 max(1, |lambda|), 1e4 eps ||A||_F)) (" + failure + ")");
  }
  Mat2N h(2 * n, 2 * n);
  h << a, -p.s, -p.q, -a.transpose();
  const double h_norm = h.norm();
  const Eigen::EigenSolver<Eigen::MatrixXd> heig(Eigen::MatrixXd(h), false);
  if (heig.info() == Eigen::Success) {
    Eigen::Index closest = 0;
    const double min_re = heig.eigenvalues().real().cwiseAbs().minCoeff(&closest);
    if (min_re <= std::sqrt(std::numeric_limits<double>::epsilon()) * h_norm) {
      // With Q >= 0 an eigenvalue on the axis is an unobservable mode of (Q, A) on the axis.
      const Eigen::SelfAdjointEigenSolver<MatN> qe(p.q, Eigen::EigenvaluesOnly);
      const double q_scale = std::max(p.q.cwiseAbs().maxCoeff(), std::numeric_limits<double>::min());
      std::complex<double> unobservable;
      if (qe.eigenvalues().minCoeff() >= -1e-12 * static_cast<double>(n) * q_scale &&
          !isDetectable(p.q, a, &unobservable) &&
          std::abs(unobservable.real()) <= 1e-9 * std::max(1.0, a.norm())) {
        throw RiccatiError(RiccatiErrorKind::kNotDetectable,
                           "(Q, A) is not detectable: mode lambda = " +
                               detail::complexToString(unobservable) +
                               " is unobservable and on the imaginary axis, so it is an "
                               "eigenvalue of the Hamiltonian and no stabilizing solution exists");
      }
      throw RiccatiError(RiccatiErrorKind::kImaginaryAxisEigenvalues,
                         "the Hamiltonian has the eigenvalue " +
                             detail::complexToString(heig.eigenvalues()(closest)) +
                             ", numerically on the imaginary axis (|Re| <= sqrt(eps) ||H||, "
                             "||H|| = " + detail::formatNumber(h_norm) +
                             "): no stabilizing solution exists or it cannot be computed "
                             "reliably (" + failure + ")");
    }
  }
  throw RiccatiError(RiccatiErrorKind::kInaccurate,
                     "the stabilizing solution exists ((A, B) stabilizable, Hamiltonian "
                     "eigenvalues off the imaginary axis) but the problem is too ill-conditioned "
                     "for this method: " + failure);
}

template <int N, int M>
typename CareSolver<N, M>::Result CareSolver<N, M>::coldSolve(const MatN& a, const MatNM& b,
                                                              const Prepared& p) const {
  const Eigen::Index n = a.rows();
  // Scaling X = beta Y turns the equation into A'Y + YA - Y (beta S) Y + Q / beta = 0.
  double beta = 1.0;
  if (options_.scale) {
    const double qn = p.q.norm();
    const double sn = p.s.norm();
    if (qn > 0.0 && sn > 0.0) beta = std::sqrt(qn / sn);
  }
  Mat2N z(2 * n, 2 * n);
  z.topLeftCorner(n, n) = a;
  z.topRightCorner(n, n) = -beta * p.s;
  z.bottomLeftCorner(n, n) = -p.q / beta;
  z.bottomRightCorner(n, n) = -a.transpose();

  // Matrix sign function by the Newton iteration Z <- (Z / c + c Z^-1) / 2 with determinantal
  // scaling c = |det Z|^(1/2n) while far from convergence (Byers 1987; Higham, Functions of
  // Matrices, ch. 5). Eigenvalues on the imaginary axis keep it from converging. An
  // ill-conditioned Z is not refused here: the residual and stability checks at the end judge
  // the result, and only a failure there leads to diagnose().
  const double two_n = static_cast<double>(2 * n);
  bool scaling = true;
  bool converged = false;
  double prev_delta = std::numeric_limits<double>::infinity();
  int it = 0;
  for (it = 1; it <= options_.max_sign_iterations; ++it) {
    const Eigen::PartialPivLU<Mat2N> lu(z);
    const auto pivots = lu.matrixLU().diagonal().cwiseAbs();
    const double pivot_ratio = pivots.minCoeff() / pivots.maxCoeff();
    if (!(pivot_ratio > std::numeric_limits<double>::epsilon())) {
      diagnose(a, b, p,
               "sign iteration " + std::to_string(it) +
                   ": the iterate is singular to working precision (LU pivot ratio " +
                   detail::formatNumber(pivot_ratio) + ")");
    }
    const Mat2N zinv = lu.inverse();
    double c = 1.0;
    if (scaling) {
      const double log_det = pivots.array().log().sum();
      c = std::exp(log_det / two_n);
    }
    const Mat2N znew = 0.5 * (z / c + c * zinv);
    const double delta = (znew - z).cwiseAbs().colwise().sum().maxCoeff() /
                         znew.cwiseAbs().colwise().sum().maxCoeff();
    z = znew;
    if (!std::isfinite(delta)) break;
    if (delta < 1e-2) scaling = false;
    if (delta <= 1e-13 || (delta < 1e-8 && delta > 0.5 * prev_delta)) {
      converged = true;  // converged, or stagnating at rounding level
      break;
    }
    prev_delta = delta;
  }
  if (!converged) {
    diagnose(a, b, p,
             "the matrix-sign iteration on the Hamiltonian did not converge in " +
                 std::to_string(options_.max_sign_iterations) + " iterations");
  }

  // The stable invariant subspace is the null space of sign(H) + I and is spanned by [I; Y]:
  // [W12; W22 + I] Y = -[W11 + I; W21], solved in the least-squares sense.
  Mat2NN lhs(2 * n, n);
  Mat2NN rhs(2 * n, n);
  lhs.topRows(n) = z.topRightCorner(n, n);
  lhs.bottomRows(n) = z.bottomRightCorner(n, n) + MatN::Identity(n, n);
  rhs.topRows(n) = z.topLeftCorner(n, n) + MatN::Identity(n, n);
  rhs.bottomRows(n) = z.bottomLeftCorner(n, n);
  const Eigen::ColPivHouseholderQR<Mat2NN> qr(lhs);
  if (qr.rank() < n) {
    diagnose(a, b, p, "the stable invariant subspace of the Hamiltonian is not a graph [I; X]");
  }
  MatN y = -qr.solve(rhs);
  Result res;
  res.sign_iterations = it;
  res.x = beta * 0.5 * (y + y.transpose());

  // Newton-Kleinman refinement on the unscaled equation while the residual keeps falling.
  MatN scratch;
  double residual = relativeResidual(a, p, res.x, &scratch);
  for (int k = 0; k < options_.max_refinement_iterations && residual > 1e-15; ++k) {
    MatN refined;
    try {
      refined = newtonStep(a, p, res.x);
    } catch (const RiccatiError&) {
      break;  // keep the sign-function solution; the checks below judge it
    }
    ++res.newton_iterations;
    const double refined_residual = relativeResidual(a, p, refined, &scratch);
    if (!(refined_residual < residual)) break;
    // Quadratic convergence has ended once a step gains less than a factor 2 near rounding level.
    const bool small_gain = refined_residual > 0.5 * residual && refined_residual <= 1e-13;
    res.x = refined;
    residual = refined_residual;
    if (small_gain) break;  // stagnating at rounding level
  }
  res.relative_residual = residual;
  if (!accept(a, b, p, &res)) {
    diagnose(a, b, p,
             "solution failed its checks: relative residual " +
                 detail::formatNumber(res.relative_residual) + " (tolerance " +
                 detail::formatNumber(options_.residual_tolerance) +
                 "), closed-loop spectral abscissa " +
                 detail::formatNumber(res.closed_loop_abscissa));
  }
  return res;
}

template <int N, int M>
typename CareSolver<N, M>::Result CareSolver<N, M>::solve(const MatN& a, const MatNM& b,
                                                          const MatN& q, const MatM& r) const {
  const Prepared p = prepare(b, q, r);
  return solve(a, p);
}

template <int N, int M>
typename CareSolver<N, M>::Result CareSolver<N, M>::solve(const MatN& a, const Prepared& p) const {
  checkA(a, p);
  return coldSolve(a, p.b, p);
}

template <int N, int M>
typename CareSolver<N, M>::Result CareSolver<N, M>::solveFrom(const MatN& a, const MatNM& b,
                                                              const MatN& q, const MatM& r,
                                                              const MatN& x0) const {
  const Prepared p = prepare(b, q, r);
  return solveFrom(a, p, x0);
}

template <int N, int M>
typename CareSolver<N, M>::Result CareSolver<N, M>::solveFrom(const MatN& a, const Prepared& p,
                                                              const MatN& x0) const {
  return solveFrom(a, p, x0, nullptr);
}

template <int N, int M>
typename CareSolver<N, M>::Result CareSolver<N, M>::solveFrom(const MatN& a, const Prepared& p,
                                                              const MatN& x0,
                                                              WarmState* state) const {
  checkA(a, p);
  const MatNM& b = p.b;
  if (x0.rows() != a.rows() || x0.cols() != a.cols()) {
    throw RiccatiError(RiccatiErrorKind::kShape, "solveFrom: x0 must be n x n like A; got " +
                                                     detail::shapeOf(x0.rows(), x0.cols()));
  }
  if (x0.allFinite()) {
    Result res;
    res.x = 0.5 * (x0 + x0.transpose());
    MatN residual;
    res.relative_residual = relativeResidual(a, p, res.x, &residual);
    const bool keeps =
        WarmState::kKeeps && state != nullptr && a.rows() <= detail::kKroneckerMaxN;
    for (int k = 0; k < options_.max_warm_iterations &&
                    res.relative_residual > options_.warm_residual_target;
         ++k) {
      // Exact Newton when the operator is factorized at this iterate, else a chord step.
      bool exact = false;
      MatN step;
      try {
        if constexpr (WarmState::kKeeps) {
          if (keeps) {
            if (!state->op_.valid()) {
              state->op_.factorize(a - p.s * res.x);
              ++res.lyapunov_factorizations;
              exact = true;
            }
            step = state->op_.solve(residual);
          }
        }
        if (!keeps) {
          step = solveLyapunov(MatN(a - p.s * res.x), residual);
          exact = true;
        }
      } catch (const RiccatiError&) {
        break;
      }
      ++res.newton_iterations;
      const MatN candidate = res.x + step;
      MatN candidate_residual;
      const double r = relativeResidual(a, p, candidate, &candidate_residual);
      const bool within = res.relative_residual <= options_.residual_tolerance;
      const bool slow = !(r <= kChordContraction * res.relative_residual);
      if (!(r < res.relative_residual)) {
        // No progress: at rounding level once within the tolerance, or after an exact Newton
        // step, the iteration ends; after a chord step, factorize at this iterate and retry.
        if (exact || within) break;
        state->op_.clear();  // a chord step: keeps is true, so state is non-null
        continue;
      }
      res.x = candidate;
      residual = candidate_residual;
      res.relative_residual = r;
      if (slow) {
        if (within) break;  // near rounding level: a new factorization would gain little
        if (keeps) state->op_.clear();
      }
    }
    const bool ok = res.relative_residual <= options_.residual_tolerance;
    if (ok && accept(a, b, p, &res)) {
      res.warm_started = true;
      return res;
    }
  }
  if (state != nullptr) state->clear();
  return coldSolve(a, b, p);
}

}  // namespace quad::math
