#pragma once

#include <stdexcept>
#include <string>

namespace quad::math {

/// Why a Riccati or Lyapunov solve was refused or failed. Every solver in this folder throws
/// RiccatiError instead of returning a NaN or non-stabilizing gain.
enum class RiccatiErrorKind {
  kShape,                     ///< matrix dimensions disagree
  kNonFinite,                 ///< an input holds NaN or infinity
  kRNotPositiveDefinite,      ///< R is not symmetric positive definite
  kQNotSymmetric,             ///< Q is not symmetric (Q may be indefinite)
  kNotStabilizable,           ///< (A, B) has an uncontrollable mode with Re >= 0
  kNotDetectable,             ///< Q >= 0 and (Q, A) has an unobservable mode on Re = 0
  kImaginaryAxisEigenvalues,  ///< the Hamiltonian has eigenvalues on (or numerically at) Re = 0
  kSingularLyapunov,          ///< Lyapunov operator singular: lambda_i + lambda_j = 0 for some i, j
  kInaccurate,                ///< residual or closed-loop check failed on the final solution
};

const char* toString(RiccatiErrorKind kind);

class RiccatiError : public std::runtime_error {
 public:
  RiccatiError(RiccatiErrorKind kind, const std::string& what)
      : std::runtime_error(std::string(toString(kind)) + ": " + what), kind_(kind) {}
  RiccatiErrorKind kind() const { return kind_; }

 private:
  RiccatiErrorKind kind_;
};

}  // namespace quad::math
