#pragma once

#include <Eigen/Core>

#include "common/model/attitude_sdc.h"

namespace quad::control {

/// The state-dependent controllability matrix W(x) = [B, A B, ..., A^(n-1) B] of eq. (23) and
/// its numerical rank (singular values above 1e-10 * sigma_max).
struct ControllabilityReport {
  int rank = 0;
  double sigma_min = 0.0;  ///< smallest singular value of W (the n-th)
  double sigma_max = 0.0;
  bool controllable() const { return rank == 6; }
};

/// Heap-allocating (SVD of a 6 x 18 matrix): a diagnostic, not for the control path.
ControllabilityReport controllability(const model::AttitudeMatrix& a,
                                      const model::AttitudeInputMatrix& b);

}  // namespace quad::control
