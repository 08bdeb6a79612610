#include "common/math/care.h"

#include <vector>

namespace quad::math {

const char* toString(RiccatiErrorKind kind) {
  switch (kind) {
    case RiccatiErrorKind::kShape: return "shape mismatch";
    case RiccatiErrorKind::kNonFinite: return "non-finite input";
    case RiccatiErrorKind::kRNotPositiveDefinite: return "R not positive definite";
    case RiccatiErrorKind::kQNotSymmetric: return "Q not symmetric";
    case RiccatiErrorKind::kNotStabilizable: return "not stabilizable";
    case RiccatiErrorKind::kNotDetectable: return "not detectable";
    case RiccatiErrorKind::kImaginaryAxisEigenvalues: return "imaginary-axis eigenvalues";
    case RiccatiErrorKind::kSingularLyapunov: return "singular Lyapunov operator";
    case RiccatiErrorKind::kInaccurate: return "inaccurate solution";
  }
  return "unknown Riccati error";
}

namespace {

constexpr double kAxisTolerance = 1e-9;
/// A computed eigenvalue is uncertain by about cond(lambda) eps ||A||; modes left of
/// -kRoundingMargin eps ||A||_F are stable beyond that for any cond(lambda) below 1e4.
constexpr double kRoundingMargin = 1e4;
constexpr double kRankTolerance = 1e-10;

/// True when every mode lambda of A with Re(lambda) >= -tol(lambda) has full rank of the stacked
/// pencil [A - lambda I, other] (columns appended when `append_columns`, else rows), tol(lambda)
/// = max(kAxisTolerance max(1, |lambda|), kRoundingMargin eps ||A||_F): a mode is examined
/// when it is near the axis relative to its own size, or within what rounding can move it. A
/// conjugate pair is examined once (A is real). `other` (B or Q) is first scaled to the norm of
/// A: a positive factor changes neither stabilizability nor detectability, and without it a tiny
/// but nonzero Q (or B) would read as rank-deficient.
bool pbhFullRank(const Eigen::MatrixXd& a, const Eigen::MatrixXd& other_raw, bool append_columns,
                 std::complex<double>* mode) {
  const Eigen::Index n = a.rows();
  const double a_scale = std::max(1.0, a.norm());
  const double other_norm = other_raw.norm();
  const Eigen::MatrixXd other =
      other_norm > 0.0 ? Eigen::MatrixXd(other_raw * (a_scale / other_norm)) : other_raw;
  const Eigen::EigenSolver<Eigen::MatrixXd> eig(a, false);
  const double scale = a_scale + other.norm();
  const double rounding = kRoundingMargin * std::numeric_limits<double>::epsilon() * a.norm();
  // The examined modes, rightmost first (the first rank-deficient one is reported).
  std::vector<std::complex<double>> modes;
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::complex<double> lambda = eig.eigenvalues()(i);
    if (lambda.imag() < 0.0) continue;  // its conjugate has the same rank
    const double tol = std::max(kAxisTolerance * std::max(1.0, std::abs(lambda)), rounding);
    if (lambda.real() >= -tol) modes.push_back(lambda);
  }
  std::sort(modes.begin(), modes.end(),
            [](std::complex<double> x, std::complex<double> y) { return x.real() > y.real(); });
  for (const std::complex<double> lambda : modes) {
    Eigen::MatrixXcd pencil;
    const Eigen::MatrixXcd shifted =
        a.cast<std::complex<double>>() - lambda * Eigen::MatrixXcd::Identity(n, n);
    if (append_columns) {
      pencil.resize(n, n + other.cols());
      pencil << shifted, other.cast<std::complex<double>>();
    } else {
      pencil.resize(n + other.rows(), n);
      pencil << shifted, other.cast<std::complex<double>>();
    }
    // Singular values only; BDCSVD is Jacobi below 16 columns and O(n^3) divide and conquer above.
    const Eigen::BDCSVD<Eigen::MatrixXcd> svd(pencil);
    const double sigma_min = svd.singularValues()(n - 1);
    if (sigma_min <= kRankTolerance * scale) {
      if (mode != nullptr) *mode = lambda;
      return false;
    }
  }
  return true;
}

}  // namespace

bool isStabilizable(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                    std::complex<double>* mode) {
  return pbhFullRank(a, b, /*append_columns=*/true, mode);
}

bool isDetectable(const Eigen::MatrixXd& q, const Eigen::MatrixXd& a, std::complex<double>* mode) {
  // Rank of [A - lambda I; Q] would square small weights against the threshold; C = Q^(1/2)
  // (symmetric square root, negative rounding-level eigenvalues set to zero) does not.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (q + q.transpose()));
  const Eigen::MatrixXd c = eig.eigenvectors() *
                            eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() *
                            eig.eigenvectors().transpose();
  return pbhFullRank(a, c, /*append_columns=*/false, mode);
}

CareResult<Eigen::Dynamic, Eigen::Dynamic> solveCare(const Eigen::MatrixXd& a,
                                                     const Eigen::MatrixXd& b,
                                                     const Eigen::MatrixXd& q,
                                                     const Eigen::MatrixXd& r,
                                                     const CareOptions& options) {
  return CareSolver<Eigen::Dynamic, Eigen::Dynamic>(options).solve(a, b, q, r);
}

}  // namespace quad::math
